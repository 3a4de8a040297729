"""``morvarid console BOAT_HOST:PORT --secret-file FILE``: the operator console.

Holds the shore link's secret, talks ``morvarid.shore/1`` to the boat and serves the
operator's page on ``--listen`` (default 127.0.0.1:8088). Prints a one-time login link
(and a new one each time one is used). Anything but loopback needs ``--cert`` and
``--key`` (TLS). ``--basemap FILE.mbtiles`` adds a raster basemap under the survey.

    morvarid console 127.0.0.1:7788 --secret-file ~/.morvarid/shore.secret
    morvarid console runs/sim-20261222-031500     # a simulated run: its port and secret

Exit codes: 0 stopped (Ctrl-C), 1 the boat refused the secret, 2 bad arguments.
"""

from __future__ import annotations

import argparse
import asyncio
import signal
import ssl
import sys

from aiohttp import web
from morvarid_control.shore_client import _parse_address, _run_secret

from morvarid_control import protocol as P

from .auth import Auth, check_listen, origins
from .boat import BoatLink, SecretRefused
from .mbtiles import MBTiles
from .server import Console


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="morvarid console", description=__doc__.split("\n")[0])
    p.add_argument("address", help="HOST:PORT of the boat's shore link, or a sim run directory")
    p.add_argument("--secret-file", default=None, help=f"shared secret file (else ${P.ENV_SECRET})")
    p.add_argument("--listen", default="127.0.0.1:8088", help="HOST:PORT to serve the page on")
    p.add_argument("--basemap", default=None, help="an MBTiles file (png/jpg tiles)")
    p.add_argument("--cert", default=None, help="TLS certificate (PEM), with --key")
    p.add_argument("--key", default=None, help="TLS private key (PEM)")
    p.add_argument("--origin", action="append", default=[], help="another allowed Origin")
    p.add_argument("--stale-after", type=float, default=2.0, help="s without telemetry: stale")
    return p


def _listen(text: str) -> tuple[str, int]:
    host, sep, port = text.rpartition(":")
    if not sep or not port.isdigit():
        raise ValueError(f"--listen must be HOST:PORT, got {text!r}")
    return host.strip("[]") or "127.0.0.1", int(port)


async def serve(args, host, port, secret, basemap) -> int:
    lhost, lport = _listen(args.listen)
    tls = None
    if args.cert or args.key:
        if not (args.cert and args.key):
            raise ValueError("--cert and --key go together")
        tls = ssl.create_default_context(ssl.Purpose.CLIENT_AUTH)
        tls.load_cert_chain(args.cert, args.key)
    check_listen(lhost, tls is not None)
    console = Console(Auth(set(), secure=tls is not None), basemap=basemap,
                      stale_after=args.stale_after)  # fmt: skip
    link = BoatLink(host, port, secret, console.on_boat_message, console.on_link_state)
    console.link = link
    runner = web.AppRunner(console.app(), access_log=None)
    await runner.setup()
    site = web.TCPSite(runner, lhost, lport, ssl_context=tls)
    await site.start()
    bound = site._server.sockets[0].getsockname()[1]
    console.auth.allowed_origins = origins(lhost, bound, tls is not None, args.origin)
    shown = f"[{lhost}]" if ":" in lhost else lhost
    console.base_url = f"{'https' if tls else 'http'}://{shown}:{bound}"
    print(f"morvarid console: boat {host}:{port}; serving {console.base_url}/", flush=True)
    print(f"morvarid console: log in (the link works once): {console.login_url()}", flush=True)
    stop = asyncio.Event()
    loop = asyncio.get_running_loop()
    for sig in (signal.SIGINT, signal.SIGTERM):
        loop.add_signal_handler(sig, stop.set)
    tasks = [asyncio.create_task(link.run()), asyncio.create_task(console.ticker())]
    waiter = asyncio.create_task(stop.wait())
    try:
        done, _ = await asyncio.wait([waiter, tasks[0]], return_when=asyncio.FIRST_COMPLETED)
        if tasks[0] in done:
            tasks[0].result()  # raises SecretRefused
        return 0
    finally:
        for t in [*tasks, waiter]:
            t.cancel()
        await runner.cleanup()


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        host, port = _parse_address(args.address)
        secret, reason = P.load_secret(args.secret_file or "")
        if secret is None and not args.secret_file:
            secret = _run_secret(args.address)
        if secret is None:
            raise ValueError(reason)
        basemap = MBTiles(args.basemap) if args.basemap else None
        return asyncio.run(serve(args, host, port, secret, basemap))
    except SecretRefused as exc:
        print(f"morvarid console: {exc} (boat {args.address}; check --secret-file)",
              file=sys.stderr, flush=True)  # fmt: skip
        return 1
    except (ValueError, OSError, ssl.SSLError) as exc:
        print(f"morvarid console: {exc}", file=sys.stderr, flush=True)
        return 2


if __name__ == "__main__":
    sys.exit(main())
