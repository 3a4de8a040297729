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
    p.add_argument(
        "--status",
        dest="no_status",
        action="store_false",
        help="the live status line even where --no-status was given before (scripts, tests)",
    )
    p.add_argument(
        "--isolated",
        action="store_true",
        help="every node in a process of its own (ignore the profile's containers)",
    )


def profile_options(profile) -> argparse.ArgumentParser:
    """A parser of the options a profile declares (``--speedup``, ``--guidance``...)."""
    p = argparse.ArgumentParser(prog=f"morvarid launch {profile.name}", add_help=False)
    for arg in profile.arguments:
        p.add_argument(arg, help=f"the {profile.name} profile's {arg}")
    for opt in profile.options.values():
        help_text = opt.help + (f" (sets {', '.join(opt.set)})" if opt.set else "")
        bare = {} if opt.const is None else {"nargs": "?", "const": opt.const}
        p.add_argument(
            f"--{opt.name.replace('_', '-')}",
            dest=f"opt_{opt.name}",
            default=None,
            help=help_text,
            metavar=opt.name.upper(),
            **bare,
        )
    return p


def bag_datum_sets(profile, values: dict, sets: list[str], out=None) -> list[str]:
    """``--set ekf.datum_*`` from the bag's ``morvarid.datum`` (a field bag's, written by
    ``morvarid ingest``) for a profile that plays a bag into an EKF; a datum given with
    ``--set`` wins (it is applied after these). Says which datum the EKF gets."""
    if "bag" not in values or "ekf" not in profile.nodes:
        return []
    from morvarid_bag import bag as bagmod

    out = out or sys.stdout
    datum = bagmod.bag_datum(values["bag"])
    given = {k: v for k, _, v in (s.partition("=") for s in sets)
             if k in ("ekf.datum_lat", "ekf.datum_lon")}  # fmt: skip
    if given:
        where = "the bag's " + (f"{datum[0]:.7f},{datum[1]:.7f}" if datum else "none")
        print(f"morvarid launch: EKF datum from --set ({', '.join(given)}; {where})", file=out)
        if len(given) < 2:
            return []
        datum = (float(given["ekf.datum_lat"]), float(given["ekf.datum_lon"]))
        extra = []
    elif datum is None:
        print("morvarid launch: EKF datum from its parameter file (the bag has no "
              f"{bagmod.DATUM_KEY})", file=out)  # fmt: skip
        return []
    else:
        print(f"morvarid launch: EKF datum {datum[0]:.7f},{datum[1]:.7f} from the bag's "
              f"{bagmod.DATUM_KEY}", file=out)  # fmt: skip
        extra = [f"ekf.datum_lat={datum[0]!r}", f"ekf.datum_lon={datum[1]!r}"]
    rec = profile.nodes.get("recorder")
    if rec is not None:  # the re-run's recording says its map datum too (report, bathy)
        label = f"{bagmod.DATUM_KEY}={datum[0]!r};{datum[1]!r}"
        custom = str(rec.set.get("custom_data") or "")
        extra.append(f"recorder.custom_data={custom + ',' if custom else ''}{label}")
    return extra


def load_launch_profile(args: argparse.Namespace, extra: list[str]):
    """The profile with its own options and the command-line overrides applied."""
    from .profiles import ProfileError, apply_overrides, bind_arguments, load_profile

    profile = load_profile(args.profile)
    opts, unknown = profile_options(profile).parse_known_args(extra)
    # nodes run in the run directory: a positional argument naming a file is made absolute
    values = {}
    for a in profile.arguments:
        v = getattr(opts, a, None)
        if v is not None:
            values[a] = str(Path(v).resolve()) if Path(v).exists() else v
    profile = bind_arguments(profile, values)
    if unknown:
        known = ", ".join("--" + o.replace("_", "-") for o in profile.options) or "none"
        raise ProfileError(
            f"unknown option(s) {' '.join(unknown)} for profile {profile.name} "
            f"(its own options: {known})"
        )
    sets, enable = [], []
    for name, opt in profile.options.items():
        value = getattr(opts, f"opt_{name}")
        if value is not None:
            if opt.enables:
                enable.append(opt.enables)  # --foxglove starts the optional foxglove node
            if opt.type == "str" and not opt.choices and Path(value).is_file():
                value = str(Path(value).resolve())  # --mission FILE: relative to here
            sets += opt.to_sets(value)
    return apply_overrides(
        profile,
        bag_datum_sets(profile, values, sets + args.sets) + sets + args.sets,
        args.remaps,
        args.without,
        args.only,
        isolate=getattr(args, "isolated", False),
        enable=enable,
    )


def cmd_launch(args: argparse.Namespace, extra: list[str]) -> int:
    from .launcher import Launcher
    from .profiles import ProfileError

    try:
        profile = load_launch_profile(args, extra)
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
        for opt in prof.options.values():
            print(f"    --{opt.name.replace('_', '-'):14s} {opt.help}")
    return 0


# subcommand -> (module, function, help): argument parsing is the module's own
TOOLS = {
    "report": ("morvarid_report.report", "main", "per-line cross-track statistics of a bag"),
    "replay": (
        "morvarid_bag.player_node",
        "replay_main",
        "publish a recorded bag again, with clock",
    ),
    "shore": ("morvarid_control.shore_client", "main", "terminal client of the shore link"),
    "console": ("morvarid_console.cli", "main", "operator console: the shore link as a web page"),
    "demo": ("morvarid_bringup.demo", "main", "the main job: a simulated survey, reported"),
    "bathy": (
        "morvarid_report.bathy",
        "main",
        "soundings, S-44 uncertainty and depth grids of bags",
    ),
    "campaign": (
        "morvarid_campaign.cli",
        "main",
        "Monte Carlo sweeps (simulated) and batches over bags, local or on Ray",
    ),
    "ingest": ("morvarid_ingest.ingest", "main", "field NMEA logs or other boats' bags -> a bag"),
    "identify": (
        "morvarid_ident.identify",
        "main",
        "the hull's eq 5 parameters from bags (system identification) -> hull.yaml",
    ),
    "resim": (
        "morvarid_ident.resim",
        "main",
        "a bag's thrusts through the simulator, open loop: divergence at 30/60/120 s",
    ),
    "rc": (
        "morvarid_sim.rc_cli",
        "main",
        "simulated RC transmitter, joystick, e-stop of the board",
    ),
}
BAG_TOOLS = {
    "info": ("morvarid_bag.bag", "info_main"),
    "repair": ("morvarid_bag.repair", "main"),
}


def run_tool(module: str, function: str, argv: list[str]) -> int:
    import importlib

    return int(getattr(importlib.import_module(module), function)(argv) or 0)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="morvarid", description="Morvarid survey boat tools")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser(
        "launch",
        help="start a profile's node graph",
        epilog="A profile may declare options of its own (sim: --speedup, --guidance, "
        "--current...): `morvarid profiles` lists them.",
    )
    add_launch_arguments(p)
    p.set_defaults(func=None)
    p = sub.add_parser("profiles", help="list the launch profiles")
    p.set_defaults(func=cmd_profiles)
    for name, (_m, _f, text) in TOOLS.items():
        sub.add_parser(name, help=text, add_help=False)
    p = sub.add_parser("bag", help="info | repair BAG", add_help=False)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] in TOOLS:
        module, function, _ = TOOLS[argv[0]]
        return run_tool(module, function, argv[1:])
    if argv and argv[0] == "bag":
        if len(argv) < 2 or argv[1] not in BAG_TOOLS:
            print("usage: morvarid bag {info,repair} BAG [...]", file=sys.stderr)
            return 2
        module, function = BAG_TOOLS[argv[1]]
        return run_tool(module, function, argv[2:])
    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    if args.command == "launch":
        return int(cmd_launch(args, extra) or 0)
    if extra:
        parser.error(f"unrecognized arguments: {' '.join(extra)}")
    return int(args.func(args) or 0)


if __name__ == "__main__":
    sys.exit(main())
