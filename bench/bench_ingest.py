"""Bench: ``morvarid ingest`` speed (lines/s, one core) and memory on a long log.

Generates a SIMULATED NMEA log once (``--mb`` MB: a 5 Hz GNSS with GGA/RMC/GSA/GSV, a
10 Hz HDT compass, a DPT sounder, some garbage; made-up values), then measures on it:

- baseline: plain line splitting of the whole file (``bytes.split`` per 1 MiB read),
  lines/s;
- ingest without the parsed topics (``Settings(parse=False)``: framing, checks, device,
  time line, raw topics to MCAP) over the whole file, with the peak RSS printed at every
  tenth of the file (memory flat: the peaks stay level);
- full ingest (raw + the drivers' parsed topics) over the first ``--parse-mb`` MB: the
  fast parse (``fastparse``) and, on the same head, the reference parse (the drivers'
  pynmea2 decoder, mappers and ROS message classes; ``Ingest(fast_parse=False)``), and the
  raw-only ingest of that head.

Prints lines/s of each (by the wall clock and per CPU second), the ratios to the
baseline, the fast parse's ratios to the raw path and to the reference parse on the same
head, the target (50,000 lines/s on one core) and the load average before and after (the
machine is shared: compare the ratios).
The process is pinned to one CPU; a 2,000-line ingest of each kind first, untimed, takes
the imports out of the timings. The log and the bags are deleted afterwards.
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import sys
import tempfile
import time
from pathlib import Path

TARGET = 50_000


def generate(path: Path, mb: float) -> int:
    from morvarid_common.framing import with_checksum

    limit = int(mb * 1e6)
    n = 0
    size = 0
    i = 0
    with open(path, "wb") as f:
        while size < limit:
            block = []
            for _ in range(2000):
                tod = 43200.0 + i * 0.2
                hh, mm, ss = int(tod // 3600) % 24, int(tod % 3600 // 60), tod % 60
                ts = f"{hh:02d}{mm:02d}{ss:05.2f}"
                lat = f"3651.{(i * 7) % 100000:05d}"
                block += [
                    with_checksum(f"GPGGA,{ts},{lat},N,05322.14000,E,1,10,0.9,-27.4,M,-18.2,M,,"),
                    with_checksum(f"GPRMC,{ts},A,{lat},N,05322.14000,E,2.0,90.0,150618,,,A"),
                    with_checksum("GPGSA,A,3,02,05,12,15,18,24,25,29,,,,,1.5,0.9,1.3"),
                    with_checksum(
                        "GPGSV,3,1,12,01,40,083,46,02,17,308,41,12,07,344,39,14,22,228,45"
                    ),
                    with_checksum(f"HEHDT,{i % 360}.{i % 10},T"),
                    with_checksum(f"HEHDT,{i % 360}.{(i + 5) % 10},T"),
                    with_checksum(f"SDDPT,{i % 30}.{i % 10},0.5"),
                ]
                if i % 97 == 0:
                    block.append("\x00\xff#garbage$GPGGA,12")
                i += 1
            data = ("\r\n".join(block) + "\r\n").encode("latin-1")
            f.write(data)
            size += len(data)
            n += len(block)
    return n


def baseline(path: Path) -> tuple[int, float, float]:
    t, c = time.perf_counter(), time.process_time()
    n = 0
    tail = b""
    with open(path, "rb") as f:
        while True:
            data = f.read(1 << 20)
            if not data:
                break
            parts = (tail + data).split(b"\n")
            tail = parts.pop()
            n += len(parts)
    return n + (1 if tail else 0), time.perf_counter() - t, time.process_time() - c


def peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def run_ingest(path: Path, out: Path, parse: bool, rss: list | None, fast: bool = True) -> tuple:
    from morvarid_ingest import ingest

    def progress(_name, done, total):
        if rss is not None and len(rss) < 10 and done >= total * (len(rss) + 1) / 10:
            rss.append(peak_rss_mb())

    ing = ingest.Ingest(out, ingest.Settings(parse=parse), progress=progress, fast_parse=fast)
    t, c = time.perf_counter(), time.process_time()
    ing.add_file(path)
    summ = ing.close()
    return summ["lines"], time.perf_counter() - t, time.process_time() - c


def rates(name: str, n: int, wall: float, cpu: float, base: tuple | None) -> tuple:
    """Print lines/s by the wall clock and per CPU second (the shared machine's load
    stretches the first), with the ratios to the baseline's and to the target."""
    w, c = n / wall, n / cpu
    text = f"{name}: {n} lines in {wall:.1f} s wall, {cpu:.1f} s CPU = {w:,.0f} lines/s wall, {c:,.0f} lines/s CPU"
    if base is not None:
        text += f" (ratio to baseline {w / base[0]:.4f} wall, {c / base[1]:.4f} CPU;"
        text += f" target {TARGET:,}: {w / TARGET:.2f}x wall, {c / TARGET:.2f}x CPU)"
    print(text, flush=True)
    return w, c


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mb", type=float, default=500.0, help="size of the generated log")
    ap.add_argument("--parse-mb", type=float, default=10.0, help="MB ingested with parsing")
    ap.add_argument("--log", type=Path, help="an already generated log to use (not deleted)")
    args = ap.parse_args(argv)
    if hasattr(os, "sched_setaffinity"):  # one core, as the target says
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[-1]})
    print("load average (1, 5, 15 min) at the start: "
          + " ".join(f"{v:.2f}" for v in os.getloadavg()))  # fmt: skip
    tmp = Path(tempfile.mkdtemp(prefix="bench-ingest-"))
    try:
        log = args.log or tmp / "sim.log"
        t = time.perf_counter()
        n = generate(log, args.mb) if args.log is None else sum(1 for _ in open(log, "rb"))
        print(f"SIMULATED log: {log.stat().st_size / 1e6:.0f} MB, {n} lines "
              f"(generated in {time.perf_counter() - t:.0f} s)")  # fmt: skip
        warm = tmp / "warm.log"  # imports and first-use set-up out of the timed runs
        with open(log, "rb") as src, open(warm, "wb") as dst:
            dst.writelines(src.readline() for _ in range(2000))
        for i, (parse, fast) in enumerate(((False, True), (True, True), (True, False))):
            run_ingest(warm, tmp / f"warm{i}", parse, None, fast)
        nb, tb, cb = baseline(log)
        base = rates("baseline (plain line splitting)", nb, tb, cb, None)
        rss: list = []
        r0 = peak_rss_mb()
        nr, tr, cr = run_ingest(log, tmp / "raw", False, rss)
        rates("ingest, raw topics only, the whole log", nr, tr, cr, base)
        print("peak RSS (MB) before and at each tenth of the log: "
              + " ".join(f"{v:.0f}" for v in [r0, *rss]))  # fmt: skip
        head = tmp / "head.log"
        with open(log, "rb") as src, open(head, "wb") as dst:
            dst.write(src.read(int(args.parse_mb * 1e6)))
            dst.write(src.readline())
        shutil.rmtree(tmp / "raw")
        name = f"first {args.parse_mb:g} MB"
        nh, th, ch = run_ingest(head, tmp / "head-raw", False, None)
        raw_head = rates(f"ingest, raw topics only, {name}", nh, th, ch, base)
        npar, tp, cp = run_ingest(head, tmp / "parsed", True, None)
        fast = rates(f"ingest with parsed topics (fast parse), {name}", npar, tp, cp, base)
        nref, tref, cref = run_ingest(head, tmp / "reference", True, None, fast=False)
        ref = rates(f"ingest with parsed topics (reference parse), {name}", nref, tref, cref, base)
        print(f"fast parse / raw only, same head: {fast[0] / raw_head[0]:.3f} wall, "
              f"{fast[1] / raw_head[1]:.3f} CPU; fast parse / reference parse: "
              f"{fast[0] / ref[0]:.2f}x wall, {fast[1] / ref[1]:.2f}x CPU")  # fmt: skip
        print(f"peak RSS at the end: {peak_rss_mb():.0f} MB")
        print("load average (1, 5, 15 min) at the end: "
              + " ".join(f"{v:.2f}" for v in os.getloadavg()))  # fmt: skip
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
