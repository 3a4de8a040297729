"""Telemetry from the shore link's publish to the page's DOM update, with N pages watching.

A ``FakeBoat`` (the shore link's real ``ShoreServer``, telemetry messages built by
``telemetry_message`` at ``--rate`` Hz from a thread, simulated values, no ROS) stands
for the boat; ``morvarid console`` runs as a subprocess on loopback; Debian's chromium
(Playwright, ``executable_path``) opens each page in a browser context of its own (a login each).
Each page's ``onTelemetry`` records ``[seq, Date.now(), ms spent]`` after it has updated
the DOM (``window.morvarid.domUpdates``); the latency of a message is that time minus the
``time.time()`` just before ``ShoreServer.broadcast_telemetry`` (one machine, one
clock); the ms spent is the page's own time in that update (JS and DOM writes), the
rest of the latency is waiting (sockets, the renderer's main thread, the CPU). The
console's CPU is its process's user+system time over the window.

Printed: the load average before and after, median and p99 latency, messages seen,
console CPU (% of one core), for the baseline of one page (``--baseline-seconds``) and
for ``--pages`` pages (``--seconds``), the ratio of the two and the verdict against the
issue's targets: median <= 100 ms, p99 <= 300 ms and < 10 % of a core at 10 Hz, 20
pages. Chromium runs with its background throttling off: each of the 20 watchers has
their page in front of them, none is a hidden tab. 30 s of measuring plus the start and
the pages opening (the total is printed).

    .venv/bin/python bench/bench_console.py [--pages 20] [--seconds 20] [--baseline-seconds 10] [--rate 10]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import psutil
from morvarid_console.testing import ConsoleProcess, FakeBoat, browser, wait_js

SECRET = b"bench-console-secret-0123456789"
# no deprioritising of pages chromium takes for background ones (each watcher has theirs
# in front of them)
THROTTLING_OFF = ["--disable-background-timer-throttling", "--disable-renderer-backgrounding",
                  "--disable-backgrounding-occluded-windows"]  # fmt: skip


def measure(b, boat, con, url: str, pages: int, seconds: float) -> tuple[dict, str]:
    """One browser context (window) per page, each logged in with its own token, as
    ``pages`` people watching: the pages of one window but the front one are throttled
    by chromium (they stopped updating in a first try)."""
    contexts, opened = [], []
    t_open = time.monotonic()
    for _ in range(pages):
        ctx = b.new_context()
        page = ctx.new_page()
        # on to the next login once this one is redeemed (the console prints the next
        # token): the pages load side by side, not one after the other
        page.goto(url, wait_until="commit", timeout=120_000)
        contexts.append(ctx)
        opened.append(page)
        url = con.next_login(url, timeout=60)
    for p in opened:
        p.wait_for_load_state("load", timeout=120_000)
        wait_js(p, "window.morvarid.domUpdates.length > 10", 120)
    print(f"  {pages} page(s) open and updating after {time.monotonic() - t_open:.0f} s",
          file=sys.stderr, flush=True)  # fmt: skip
    for p in opened:
        p.evaluate("() => { window.morvarid.domUpdates.length = 0; }")
    proc = psutil.Process(con.proc.pid)
    c0, t0 = proc.cpu_times(), time.monotonic()
    seq0 = boat.seq
    time.sleep(seconds)
    c1, t1 = proc.cpu_times(), time.monotonic()
    seq1 = boat.seq
    closed = sum(p.evaluate("() => window.morvarid.reconnects || 0") for p in opened)
    lat, cost = [], []  # latency; the page's own time in its update (JS + DOM writes)
    per_page = []
    for p in opened:
        ups = p.evaluate("() => window.morvarid.domUpdates")
        per_page.append(len(ups))
        for seq, t_dom, spent in ups:
            if seq0 < seq <= seq1 and seq in boat.published:
                lat.append(t_dom - 1000.0 * boat.published[seq])
                cost.append(spent)
    status = opened[0].evaluate("async () => (await fetch('/status')).json()")
    for ctx in contexts:
        ctx.close()
    cpu = (c1.user - c0.user + c1.system - c0.system) / (t1 - t0)
    lat.sort() if lat else lat.append(float("nan"))
    cost.sort() if cost else cost.append(float("nan"))
    return {
        "status": status,
        "pages": pages,
        "sent": seq1 - seq0,
        "seen": len(lat),
        "median": statistics.median(lat),
        "p99": lat[min(len(lat) - 1, int(0.99 * len(lat)))],
        "cpu": 100.0 * cpu,
        "cost": statistics.median(cost),
        "cost99": cost[min(len(cost) - 1, int(0.99 * len(cost)))],
        "per_page": per_page,
        "closed": closed,
    }, url


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--pages", type=int, default=20)
    ap.add_argument("--seconds", type=float, default=20.0, help="s measured with --pages pages")
    ap.add_argument("--baseline-seconds", type=float, default=10.0, help="s with one page")
    ap.add_argument("--rate", type=float, default=10.0)
    args = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="bench-console-"))
    secret = tmp / "secret"
    secret.write_bytes(SECRET)
    os.chmod(secret, 0o600)
    boat = FakeBoat(SECRET, rate=args.rate)
    con = ConsoleProcess(f"127.0.0.1:{boat.port}", "--secret-file", str(secret),
                         "--listen", "127.0.0.1:0", log=tmp / "console.log")  # fmt: skip
    load0 = os.getloadavg()
    t0 = time.monotonic()
    try:
        url = con.wait_login()
        rows = []
        with browser(THROTTLING_OFF) as b:
            for n, secs in ((1, args.baseline_seconds), (args.pages, args.seconds)):
                row, url = measure(b, boat, con, url, n, secs)
                rows.append(row)
    finally:
        con.stop()
        boat.stop()
    load1 = os.getloadavg()
    print(f"console telemetry latency, shore link publish -> page DOM update, {args.rate:g} Hz, "
          f"loopback, {args.baseline_seconds:g} s with 1 page, {args.seconds:g} s with "
          f"{args.pages} (simulated telemetry; {time.monotonic() - t0:.0f} s in all):")  # fmt: skip
    print(f"  load average (1, 5, 15 min) before {_load(load0)}, after {_load(load1)} "
          f"on {os.cpu_count()} cores")  # fmt: skip
    for r in rows:
        print(
            f"  {r['pages']:3d} page(s): median {r['median']:6.1f} ms  p99 {r['p99']:6.1f} ms  "
            f"({r['seen']} updates of {r['sent']} messages x {r['pages']} pages)  "
            f"console CPU {r['cpu']:4.1f} % of a core; the page's own update "
            f"{r['cost']:.2f} ms median, {r['cost99']:.2f} ms p99"
        )
    print("  updates per page:", [r["per_page"] for r in rows])
    print("  WebSocket reconnects of the pages:", [r["closed"] for r in rows])
    print("  console status:", [r["status"] for r in rows])
    one, many = rows
    print(
        f"  ratio {many['pages']} pages / 1 page: median {many['median'] / one['median']:.2f}, "
        f"p99 {many['p99'] / one['p99']:.2f}, CPU {many['cpu'] / max(one['cpu'], 1e-9):.2f}"
    )
    ok = many["median"] <= 100 and many["p99"] <= 300 and many["cpu"] < 10
    print(
        f"  verdict at {many['pages']} pages: median {many['median']:.1f} ms (<= 100), "
        f"p99 {many['p99']:.1f} ms (<= 300), CPU {many['cpu']:.1f} % (< 10): "
        f"{'targets MET' if ok else 'targets NOT met'} (load average {load1[0]:.2f})"
    )
    return 0


def _load(avg) -> str:
    return "/".join(f"{x:.2f}" for x in avg)


if __name__ == "__main__":
    raise SystemExit(main())
