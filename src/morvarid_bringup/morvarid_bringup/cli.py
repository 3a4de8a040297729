"""``morvarid``: the project's command line.

morvarid launch PROFILE [options]   start a profile's node graph (sim, boat, replay)
morvarid profiles                   list the profiles
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path


def _default_run_dir(profile: str) -> Path:
    stamp = time.strftime("%Y%m%d-%H%M%S")
    return Path("runs") / f"{Path(profile).stem}-{stamp}"


def add_launch_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("profile", help="profile name (sim, boat, replay) or a profile YAML file")
    p.add_argument(
        "--domain-id",
        type=int,
        default=None,
        help="ROS_DOMAIN_ID for every node (default: $ROS_DOMAIN_ID, else 0)",
    )
    p.add_argument("--run-dir", type=Path, default=None, help="run directory (logs, params, bag)")
    p.add_argument(
        "--duration", type=float, default=None, help="stop after this many wall-clock seconds"
    )
    p.add_argument(
        "--set",
        dest="sets",
        action="append",
        default=[],
        metavar="NODE.PARAM=VALUE",
        help="override a node parameter (value parsed as YAML; NODE may be *)",
    )
    p.add_argument("--remap", dest="remaps", action="append", default=[], metavar="NODE:FROM:=TO")
    p.add_argument("--without", action="append", default=[], metavar="NODE", help="leave out")
    p.add_argument("--only", action="append", default=[], metavar="NODE", help="start only")
    p.add_argument(
        "--startup-timeout",
        type=float,
        default=60.0,
        help="seconds to wait for every node to appear in the ROS graph (default 60)",
    )
    p.add_argument("--no-status", action="store_true", help="no live status line")


def cmd_launch(args: argparse.Namespace) -> int:
    from .launcher import Launcher
    from .profiles import ProfileError, apply_overrides, load_profile

    try:
        profile = apply_overrides(
            load_profile(args.profile), args.sets, args.remaps, args.without, args.only
        )
    except ProfileError as exc:
        print(f"morvarid launch: {exc}", file=sys.stderr)
        return 2
    domain = args.domain_id
    if domain is None:
        domain = int(os.environ.get("ROS_DOMAIN_ID", "0") or 0)
    if not 0 <= domain <= 232:
        print(f"morvarid launch: --domain-id {domain} is out of range 0..232", file=sys.stderr)
        return 2
    run_dir = args.run_dir or _default_run_dir(profile.name)
    launcher = Launcher(
        profile,
        run_dir,
        domain,
        duration=args.duration,
        startup_timeout=args.startup_timeout,
        status=not args.no_status,
    )
    return launcher.run()


def cmd_profiles(_args: argparse.Namespace) -> int:
    from .profiles import load_profile, profiles_dir

    for path in sorted(profiles_dir().glob("*.yaml")):
        prof = load_profile(str(path))
        print(f"{prof.name:10s} {len(prof.nodes):2d} nodes  {prof.description}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="morvarid", description="Morvarid survey boat tools")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("launch", help="start a profile's node graph")
    add_launch_arguments(p)
    p.set_defaults(func=cmd_launch)
    p = sub.add_parser("profiles", help="list the launch profiles")
    p.set_defaults(func=cmd_profiles)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return int(args.func(args) or 0)


if __name__ == "__main__":
    sys.exit(main())
