"""``morvarid report BAG``: the paper's per-line accuracy table from a recorded run.

Design notes: ``docs/design/report.md``, section ``morvarid_report.report``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from morvarid_common import contract
from morvarid_common.angles import wrap_pi, yaw_from_quaternion
from morvarid_common.timeutil import stamp_or_log_time as _stamp

from morvarid_bag import bag as bagmod

from . import stats

REL_TOPICS = {
    "plan": contract.MISSION_PLAN,
    "path": contract.MISSION_PATH,
    "odom": contract.ODOMETRY,
    "truth": contract.SIM_GROUND_TRUTH,
    "t_port": contract.THRUSTER_PORT,
    "t_stbd": contract.THRUSTER_STBD,
    "wrench": contract.GUIDANCE_CMD_WRENCH,
    "cte": contract.GUIDANCE_CROSS_TRACK_ERROR,
    "progress": contract.GUIDANCE_PROGRESS,
}


@dataclass
class Track:
    """Pose and body velocity series of an Odometry topic (``map`` ENU, FLU twist)."""

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    psi: np.ndarray
    u: np.ndarray
    v: np.ndarray
    r: np.ndarray

    @property
    def xy(self) -> np.ndarray:
        return np.column_stack([self.x, self.y])

    def __len__(self) -> int:
        return int(self.t.size)


@dataclass
class RunData:
    """What the report needs from one bag."""

    bag: str
    name: str
    custom_data: dict
    simulated: bool
    plan: dict | None
    path_points: np.ndarray
    lines: list
    est: Track | None
    truth: Track | None
    series: dict = field(default_factory=dict)  # name -> (t, values)
    t0: float = 0.0
    gaps: list = field(default_factory=list)  # skipped stretches (guidance/progress)

    @property
    def source(self) -> str:
        if self.simulated:
            return "simulated"
        return str(self.custom_data.get(bagmod.SOURCE_KEY, "recorded"))


def gaps_from_progress(texts) -> list[dict]:
    """The gaps of the newest ``guidance/progress`` JSON text (newest last) that has them:
    ``{"line": 1-based, "start_m", "end_m"}`` (an open gap's ``end_m`` None)."""
    for text in reversed(list(texts)):
        try:
            d = json.loads(text)
        except (TypeError, json.JSONDecodeError):
            continue
        gaps = d.get("gaps") if isinstance(d, dict) else None
        if isinstance(gaps, list):
            return [g for g in gaps if isinstance(g, dict) and isinstance(g.get("line"), int)]
    return []


def _odom_rows(rows) -> Track | None:
    if rows is None or not len(rows):
        return None
    a = np.asarray(rows, dtype=float)
    order = np.argsort(a[:, 0], kind="stable")
    a = a[order]
    psi = yaw_from_quaternion(a[:, 3], a[:, 4], a[:, 5], a[:, 6])
    return Track(a[:, 0], a[:, 1], a[:, 2], psi, a[:, 7], a[:, 8], a[:, 9])


# Column decoding of fixed-layout CDR messages.
#
# Why not only rosbags' deserialize_cdr: an hour-long survey bag holds about 150 000
# Odometry messages per topic and building a message object for each costs about as
# much as reading the bag. Within one topic every message has the same layout (same
# frame ids), so the fields the report needs sit at the same byte offsets, computed
# here from the CDR rules (XCDR1, little endian: primitives aligned to their size
# relative to the end of the 4-byte encapsulation header; strings as uint32 length
# with the NUL). Each group of equal layout is checked against rosbags' deserialiser
# (first and last message, every field used); anything else (big endian, other
# layouts, a failed check) goes through rosbags.
_CDR_LE = (b"\x00\x01", b"\x00\x03")


def _align(p: int, n: int) -> int:
    return (p + n - 1) // n * n


def _odometry_layout(raw: bytes) -> tuple[int, int, int, int] | None:
    """(frame_id length, child length, pose offset, twist offset) in ``raw``, or None."""
    if raw[:2] not in _CDR_LE or len(raw) < 16:
        return None
    flen = int.from_bytes(raw[12:16], "little")
    p = _align(8 + 4 + flen, 4)
    if 4 + p + 4 > len(raw):
        return None
    clen = int.from_bytes(raw[4 + p : 8 + p], "little")
    p = _align(p + 4 + clen, 8)
    pose = 4 + p
    twist = pose + 7 * 8 + 36 * 8
    if twist + 6 * 8 + 36 * 8 != len(raw):
        return None
    return flen, clen, pose, twist


def _odometry_slow(items, decode) -> list:
    out = []
    for log_ns, raw in items:
        m = decode(raw)
        p, tw = m.pose.pose, m.twist.twist
        out.append((_stamp(m.header, log_ns), p.position.x, p.position.y, p.orientation.x,
                    p.orientation.y, p.orientation.z, p.orientation.w, tw.linear.x,
                    tw.linear.y, tw.angular.z))  # fmt: skip
    return out


def odometry_array(items, decode) -> np.ndarray:
    """Rows (t, x, y, qx, qy, qz, qw, u, v, r) of nav_msgs/Odometry ``(log_ns, raw)``."""
    groups: dict[tuple, list] = {}
    rows: list = []
    for log_ns, raw in items:
        lay = _odometry_layout(raw)
        if lay is None:
            rows += _odometry_slow([(log_ns, raw)], decode)
        else:
            groups.setdefault((len(raw), *lay), []).append((log_ns, raw))
    blocks = [np.asarray(rows, dtype=float).reshape(-1, 10)]
    for (length, _, _, pose, twist), group in groups.items():
        buf = np.frombuffer(b"".join(r for _, r in group), dtype=np.uint8).reshape(-1, length)
        sec = np.ascontiguousarray(buf[:, 4:8]).view("<i4")[:, 0].astype(float)
        nsec = np.ascontiguousarray(buf[:, 8:12]).view("<u4")[:, 0].astype(float)
        t = sec + nsec * 1e-9
        log = np.array([ln for ln, _ in group], dtype=float) * 1e-9
        t = np.where(t > 0, t, log)
        pose_v = np.ascontiguousarray(buf[:, pose : pose + 56]).view("<f8")
        tw = np.ascontiguousarray(buf[:, twist : twist + 48]).view("<f8")
        block = np.column_stack([t, pose_v[:, 0:2], pose_v[:, 3:7], tw[:, 0:2], tw[:, 5]])
        check = _odometry_slow([group[0], group[-1]], decode)
        if not np.allclose(block[[0, -1]], np.asarray(check), rtol=0, atol=1e-9, equal_nan=True):
            block = np.asarray(_odometry_slow(group, decode), dtype=float)
        blocks.append(block)
    return np.vstack(blocks)


def float64_array(items, decode) -> np.ndarray:
    """Rows (log time s, value) of std_msgs/Float64 ``(log_ns, raw)`` items."""
    if not items:
        return np.zeros((0, 2))
    fast = [(ln, r) for ln, r in items if len(r) == 12 and r[:2] in _CDR_LE]
    slow = [(ln, r) for ln, r in items if not (len(r) == 12 and r[:2] in _CDR_LE)]
    out = [np.array([(ln * 1e-9, decode(r).data) for ln, r in slow], dtype=float).reshape(-1, 2)]
    if fast:
        buf = np.frombuffer(b"".join(r for _, r in fast), dtype=np.uint8).reshape(-1, 12)
        vals = np.ascontiguousarray(buf[:, 4:12]).view("<f8")[:, 0]
        if vals[0] != decode(fast[0][1]).data and not np.isnan(vals[0]):
            vals = np.array([decode(r).data for _, r in fast], dtype=float)
        out.append(np.column_stack([np.array([ln for ln, _ in fast], dtype=float) * 1e-9, vals]))
    a = np.vstack(out)
    return a[np.argsort(a[:, 0], kind="stable")]


def load_run(path, min_line_length: float = 50.0, max_turn_deg: float = 10.0) -> RunData:
    """Read the report's topics from the bag at ``path``; a bag with no plan and no
    odometry (a field recording) gets its lines from the GNSS track
    (``tracklines``, ``min_line_length`` m, ``max_turn_deg``)."""
    from . import tracklines

    with bagmod.BagReader(path) as reader:
        topics = {k: reader.find(rel) for k, rel in REL_TOPICS.items()}
        wanted = {v: k for k, v in topics.items() if v is not None}
        raw_by_kind: dict[str, list] = {k: [] for k in REL_TOPICS}
        for topic, log_ns, raw in reader.messages(wanted):
            raw_by_kind[wanted[topic]].append((log_ns, raw))

        def decoder(kind):
            return lambda raw: reader.decode(topics[kind], raw)

        plan_text = None
        if raw_by_kind["plan"]:
            plan_text = decoder("plan")(raw_by_kind["plan"][-1][1]).data  # the last plan wins
        path_points: list = []
        if raw_by_kind["path"]:
            msg = decoder("path")(raw_by_kind["path"][-1][1])
            path_points = [(ps.pose.position.x, ps.pose.position.y) for ps in msg.poses]
        odom = {k: odometry_array(raw_by_kind[k], decoder(k)) if raw_by_kind[k] else None
                for k in ("odom", "truth")}  # fmt: skip
        scalars = {k: float64_array(raw_by_kind[k], decoder(k))
                   for k in ("t_port", "t_stbd", "cte") if raw_by_kind[k]}  # fmt: skip
        wrench = []
        for log_ns, raw in raw_by_kind["wrench"]:
            msg = decoder("wrench")(raw)
            wrench.append((_stamp(msg.header, log_ns), msg.wrench.force.x, msg.wrench.torque.z))
        # the gaps: the newest progress message that carries them (decoded from the end)
        gaps = gaps_from_progress(
            decoder("progress")(raw).data for _, raw in raw_by_kind["progress"][-50:]
        )
        custom = dict(reader.custom_data)
        fallback = None if raw_by_kind["odom"] else tracklines.fix_track(reader)
        simulated = reader.simulated
        start = reader.start_ns * 1e-9
        name = reader.path.name
        bag_path = str(reader.path)

    plan = None
    if plan_text:
        try:
            plan = json.loads(plan_text)
        except json.JSONDecodeError as exc:
            raise bagmod.BagError(f"{bag_path}: mission/plan is not JSON ({exc})") from exc
    if plan is not None:
        lines = stats.lines_from_plan(plan)
        if not path_points:
            path_points = [tuple(p) for p in plan.get("points") or []]
    else:
        lines = stats.lines_from_path(path_points)
    est = _odom_rows(odom["odom"])
    if est is None and fallback is not None:  # no EKF in the bag: the GNSS antenna's track
        t, x, y, course, speed, datum = fallback
        est = Track(t, x, y, course, speed, np.zeros_like(t), np.zeros_like(t))
        where = "the bag's morvarid.datum" if bagmod.parse_datum(custom) else "its first fix"
        custom["morvarid.report.track"] = (
            f"gnss/fix (no odometry/filtered in the bag; map datum {datum[0]:.7f},"
            f"{datum[1]:.7f} from {where})"
        )
    if not lines and plan is None and est is not None:
        lines = tracklines.find_lines(est.t, est.x, est.y, min_line_length, max_turn_deg)
        custom["morvarid.report.lines"] = "the track (best-fit straight runs)"
    truth = _odom_rows(odom["truth"])
    series = {k: (a[:, 0], a[:, 1]) for k, a in scalars.items() if len(a)}
    if wrench:
        a = np.asarray(wrench, dtype=float)
        series["tau_u_cmd"] = (a[:, 0], a[:, 1])
        series["tau_r_cmd"] = (a[:, 0], a[:, 2])
    t0 = float(est.t[0]) if est is not None and len(est) else start
    return RunData(
        bag=bag_path,
        name=name,
        custom_data=custom,
        simulated=simulated,
        plan=plan,
        path_points=np.asarray(path_points, dtype=float).reshape(-1, 2),
        lines=lines,
        est=est,
        truth=truth,
        series=series,
        t0=t0,
        gaps=gaps,
    )


# ---------------------------------------------------------------------------------------
# Analysis
# ---------------------------------------------------------------------------------------
@dataclass
class LineReport:
    index: int
    direction: str
    length: float
    estimate: stats.LineStats
    truth: stats.LineStats | None = None
    position_error: stats.ErrorSummary | None = None
    heading_error_deg: stats.ErrorSummary | None = None
    t_start: float = float("nan")
    t_end: float = float("nan")
    mask: np.ndarray | None = None  # estimate samples used
    gaps: list = field(default_factory=list)  # (start_m, end_m or None) skipped stretches

    def as_dict(self) -> dict:
        return {
            "index": self.index,
            "number": self.index + 1,
            "direction": self.direction,
            "length_m": self.length,
            "t_start": self.t_start,
            "t_end": self.t_end,
            "estimate": self.estimate.as_dict(),
            "truth": self.truth.as_dict() if self.truth else None,
            "ekf_position_error_m": self.position_error.as_dict() if self.position_error else None,
            "ekf_heading_error_deg": (
                self.heading_error_deg.as_dict() if self.heading_error_deg else None
            ),
            "gaps": [{"start_m": a, "end_m": b} for a, b in self.gaps],
        }


@dataclass
class RunReport:
    run: RunData
    lines: list
    overall: stats.LineStats
    overall_truth: stats.LineStats | None
    lead_in: float
    lead_out: float
    corridor: float
    position_error: stats.ErrorSummary | None = None
    heading_error_deg: stats.ErrorSummary | None = None
    frame: str = "port"

    def line_dicts(self, run_index: int | None = None) -> list[dict]:
        out = []
        for ln in self.lines:
            d = {
                "bag": self.run.name,
                "source": self.run.source,
                "simulated": self.run.simulated,
            }
            if run_index is not None:
                d["run"] = run_index
            d.update(ln.as_dict())
            d["frame"] = self.frame
            d["lead_in_m"] = self.lead_in
            out.append(d)
        return out


def analyse(
    run: RunData,
    lead_in: float = 10.0,
    lead_out: float = 0.0,
    corridor: float | None = None,
    heading_tol_deg: float = 45.0,
    max_gap: float = 0.5,
    frame: str = "port",
) -> RunReport:
    """Per-line statistics of ``run`` (turns and the first ``lead_in`` m left out).

    ``frame``: ``port`` (+ to port of each line's direction) or ``fixed`` (+ toward the
    first line's port side on every line; see the module docstring).
    """
    if frame not in FRAMES:
        raise ValueError(f"frame must be one of {FRAMES}, got {frame!r}")
    if corridor is None:
        spacing = (run.plan or {}).get("line_spacing")
        corridor = 0.5 * float(spacing) if spacing else 10.0
    tol = math.radians(heading_tol_deg)
    reports = []
    all_e, all_true = [], []
    est, truth = run.est, run.truth
    if est is None or not len(est):
        raise bagmod.BagError(f"{run.bag}: no odometry/filtered messages to report on")
    course = stats.course_over_ground(est.psi, est.u, est.v)
    if truth is not None and len(truth) >= 2:
        t_course = stats.course_over_ground(truth.psi, truth.u, truth.v)
        tx, okx = stats.interp_aligned(truth.t, truth.x, est.t, max_gap)
        ty, _ = stats.interp_aligned(truth.t, truth.y, est.t, max_gap)
        tpsi, _ = stats.interp_angle(truth.t, truth.psi, est.t, max_gap)
        pos_err = np.where(okx, np.hypot(est.x - tx, est.y - ty), np.nan)
        head_err = np.where(okx, np.degrees(wrap_pi(est.psi - tpsi)), np.nan)
    else:
        truth = None
        pos_err = head_err = None
    for line in run.lines:
        if line.length <= lead_in + lead_out:
            continue
        sign = fixed_sign(run.lines, line) if frame == "fixed" else 1.0
        mask = stats.select_on_line(est.xy, course, line, lead_in, lead_out, corridor, tol)
        _, e = stats.along_cross(est.xy[mask], line)
        e = sign * e
        rep = LineReport(line.index, line.label, line.length, stats.line_stats(e), mask=mask)
        rep.gaps = [(g.get("start_m"), g.get("end_m")) for g in run.gaps
                    if g["line"] == line.index + 1]  # fmt: skip
        if mask.any():
            rep.t_start, rep.t_end = float(est.t[mask][0]), float(est.t[mask][-1])
        all_e.append(e)
        if truth is not None:
            tmask = stats.select_on_line(truth.xy, t_course, line, lead_in, lead_out, corridor, tol)
            _, et = stats.along_cross(truth.xy[tmask], line)
            et = sign * et
            rep.truth = stats.line_stats(et)
            all_true.append(et)
            rep.position_error = stats.error_summary(pos_err[mask])
            rep.heading_error_deg = stats.error_summary(head_err[mask])
        reports.append(rep)
    overall = stats.line_stats(np.concatenate(all_e) if all_e else [])
    overall_truth = None
    if truth is not None:
        overall_truth = stats.line_stats(np.concatenate(all_true) if all_true else [])
    return RunReport(
        run=run,
        lines=reports,
        overall=overall,
        overall_truth=overall_truth,
        lead_in=lead_in,
        lead_out=lead_out,
        corridor=corridor,
        position_error=stats.error_summary(pos_err) if pos_err is not None else None,
        heading_error_deg=stats.error_summary(head_err) if head_err is not None else None,
        frame=frame,
    )


FRAMES = ("port", "fixed")
FRAME_TEXT = {
    "port": "+ = port of line direction",
    "fixed": "fixed frame, + = port side of line 1 on every line (North for a W->E line 1)",
}


def fixed_sign(lines, line) -> float:
    """+1 when ``line``'s port side is the first line's port side, else -1."""
    first = lines[0]
    h0, h = first.heading, line.heading
    return 1.0 if math.cos(h - h0) >= 0.0 else -1.0


# ---------------------------------------------------------------------------------------
# Text output
# ---------------------------------------------------------------------------------------
def _f(x: float, w: int = 7, p: int = 3) -> str:
    return f"{x:{w}.{p}f}" if x == x else f"{'-':>{w}}"


def _stats_rows(title: str, rows) -> list[str]:
    out = [
        title,
        f"{'line':>4} {'dir':<7}{'n':>6} {'range':>7} {'min':>7} {'max':>7} "
        f"{'mean':>7} {'SD':>7} {'RMSE':>7}",
    ]
    for label, direction, s in rows:
        out.append(
            f"{label:>4} {direction:<7}{s.n:>6} {_f(s.range)} {_f(s.min)} {_f(s.max)} "
            f"{_f(s.mean)} {_f(s.sd)} {_f(s.rmse)}"
        )
    return out


def header(rep: RunReport) -> str:
    run = rep.run
    tag = "SIMULATED run" if run.simulated else f"{run.source} run"
    return (
        f"Morvarid survey report: {run.name} [{tag}]\n"
        f"bag {run.bag}; {len(run.lines)} survey lines from "
        f"{contract.MISSION_PLAN if run.plan is not None else run.custom_data.get('morvarid.report.lines', contract.MISSION_PATH)}; turns excluded, "
        f"lead-in {rep.lead_in:g} m, lead-out {rep.lead_out:g} m, corridor "
        f"+-{rep.corridor:g} m"
    )


def format_report(rep: RunReport) -> str:
    lines = [header(rep), ""]
    rows = [(str(ln.index + 1), ln.direction, ln.estimate) for ln in rep.lines]
    rows.append(("all", "", rep.overall))
    lines += _stats_rows(
        "Signed cross-track error from the boat's "
        f"{rep.run.custom_data.get('morvarid.report.track', 'estimate (odometry/filtered)')}, m, "
        f"{FRAME_TEXT[rep.frame]}:",
        rows,
    )
    if rep.overall_truth is not None:
        lines.append("")
        rows = [(str(ln.index + 1), ln.direction, ln.truth) for ln in rep.lines]
        rows.append(("all", "", rep.overall_truth))
        lines += _stats_rows("True cross-track error (sim/ground_truth, simulated), m:", rows)
        lines.append("")
        lines.append("EKF error against ground truth (simulated):")
        lines.append(
            f"{'line':>4} {'dir':<7}{'n':>6} {'pos RMS':>8} {'pos max':>8} "
            f"{'hdg mean':>9} {'hdg RMS':>8} (m, m, deg, deg)"
        )
        for ln in rep.lines:
            pe, he = ln.position_error, ln.heading_error_deg
            lines.append(
                f"{ln.index + 1:>4} {ln.direction:<7}{pe.n:>6} {_f(pe.rms, 8)} "
                f"{_f(pe.max_abs, 8)} {_f(he.mean, 9, 2)} {_f(he.rms, 8, 2)}"
            )
        pe, he = rep.position_error, rep.heading_error_deg
        lines.append(
            f"{'run':>4} {'':<7}{pe.n:>6} {_f(pe.rms, 8)} {_f(pe.max_abs, 8)} "
            f"{_f(he.mean, 9, 2)} {_f(he.rms, 8, 2)}"
        )
    if rep.run.gaps:
        lines.append("")
        lines.append(
            "Gaps: stretches of line skipped while avoiding obstacles "
            f"({contract.GUIDANCE_PROGRESS}), m along the line from its start:"
        )
        for ln in rep.lines:
            parts = [
                f"{a:.1f}-{'open' if b is None else f'{b:.1f}'}"
                + ("" if b is None else f" ({b - a:.1f} m)")
                for a, b in ln.gaps
            ]
            lines.append(f"{ln.index + 1:>4} {ln.direction:<7} {', '.join(parts) or 'none'}")
    return "\n".join(lines)


def format_against(a: RunReport, b: RunReport) -> str:
    """Two runs line by line: mean, SD and RMSE of the estimate's cross-track error."""
    la, lb = {x.index: x for x in a.lines}, {x.index: x for x in b.lines}
    ta = f"A: {a.run.name} ({a.run.source})"
    tb = f"B: {b.run.name} ({b.run.source})"
    out = [
        "Side by side (estimate's signed cross-track error, m)",
        ta,
        tb,
        f"{'line':>4} {'dir':<7}{'mean A':>8}{'mean B':>8}{'SD A':>8}{'SD B':>8}"
        f"{'RMSE A':>8}{'RMSE B':>8}",
    ]
    nan = stats.line_stats([])
    for idx in sorted(set(la) | set(lb)):
        sa = la[idx].estimate if idx in la else nan
        sb = lb[idx].estimate if idx in lb else nan
        d = (la.get(idx) or lb.get(idx)).direction
        out.append(
            f"{idx + 1:>4} {d:<7}{_f(sa.mean, 8)}{_f(sb.mean, 8)}{_f(sa.sd, 8)}{_f(sb.sd, 8)}"
            f"{_f(sa.rmse, 8)}{_f(sb.rmse, 8)}"
        )
    out.append(
        f"{'all':>4} {'':<7}{_f(a.overall.mean, 8)}{_f(b.overall.mean, 8)}"
        f"{_f(a.overall.sd, 8)}{_f(b.overall.sd, 8)}{_f(a.overall.rmse, 8)}"
        f"{_f(b.overall.rmse, 8)}"
    )
    return "\n".join(out)


def compare_estimates(a, b, max_gap: float = 0.5, windows=None, skip_s: float = 0.0) -> dict:
    """RMS difference of two runs' EKF estimates (``odometry/filtered``).

    ``a`` and ``b`` are bag paths or ``RunData``. B's position and heading are linearly
    interpolated (heading unwrapped) at A's stamps over the common time span, never
    across a gap in B longer than ``max_gap`` s; ``skip_s`` leaves out the first seconds
    of that span (the two filters' initialisation transients: a live EKF initialises on
    whatever it had received when its process came up, which a bag only approximately
    tells). Returns ``n`` (compared samples),
    ``t_start``/``t_end``/``span_s`` (common span, s), ``coverage`` (compared fraction
    of A's samples in that span), ``position_rms_m``, ``position_max_m``,
    ``heading_rms_deg``, ``heading_max_deg``, ``a_samples``/``b_samples``; with
    ``windows`` (``{name: (t0, t1)}``, e.g. the survey lines' time spans) the same per
    window under ``windows``. NaN (JSON null) when nothing overlaps.
    """
    ra = a if isinstance(a, RunData) else load_run(a)
    rb = b if isinstance(b, RunData) else load_run(b)
    ea, eb = ra.est, rb.est
    if ea is None or eb is None or len(ea) < 2 or len(eb) < 2:
        raise bagmod.BagError("compare_estimates: both bags need odometry/filtered messages")
    t0, t1 = max(ea.t[0], eb.t[0]) + max(skip_s, 0.0), min(ea.t[-1], eb.t[-1])
    inside = (ea.t >= t0) & (ea.t <= t1)
    bx, ok = stats.interp_aligned(eb.t, eb.x, ea.t, max_gap)
    by, _ = stats.interp_aligned(eb.t, eb.y, ea.t, max_gap)
    bpsi, _ = stats.interp_angle(eb.t, eb.psi, ea.t, max_gap)
    ok &= inside
    dpos = np.hypot(ea.x - bx, ea.y - by)
    dhdg = np.abs(np.degrees(wrap_pi(ea.psi - bpsi)))

    def summary(mask) -> dict:
        m = mask & ok
        n = int(m.sum())
        nan = float("nan")
        rms = (lambda v: float(np.sqrt(np.mean(v[m] ** 2)))) if n else (lambda v: nan)
        peak = (lambda v: float(np.max(v[m]))) if n else (lambda v: nan)
        return {
            "n": n,
            "position_rms_m": rms(dpos),
            "position_max_m": peak(dpos),
            "heading_rms_deg": rms(dhdg),
            "heading_max_deg": peak(dhdg),
        }

    out = {
        "a": ra.name,
        "b": rb.name,
        "t_start": float(t0),
        "t_end": float(t1),
        "span_s": float(max(t1 - t0, 0.0)),
        "a_samples": len(ea),
        "b_samples": len(eb),
    }
    out.update(summary(np.ones(len(ea), dtype=bool)))
    out["coverage"] = out["n"] / int(inside.sum()) if inside.any() else float("nan")
    if windows:
        out["windows"] = {
            str(k): summary((ea.t >= w0) & (ea.t <= w1)) for k, (w0, w1) in windows.items()
        }
    return out


def line_windows(rep: RunReport) -> dict:
    """``{line number: (t_start, t_end)}`` of a report's survey lines (estimate stamps)."""
    return {
        ln.index + 1: (ln.t_start, ln.t_end)
        for ln in rep.lines
        if math.isfinite(ln.t_start) and math.isfinite(ln.t_end)
    }


def format_comparison(c: dict) -> str:
    """Text block of ``compare_estimates`` (per line when it has ``windows``)."""
    out = [
        f"EKF estimate of B against A ({c['b']} vs {c['a']}), B interpolated at A's stamps "
        f"over the common span {c['t_start']:.2f}..{c['t_end']:.2f} s "
        f"({c['n']} samples, coverage {c['coverage']:.3f}):",
        f"{'':>4} {'n':>6} {'pos RMS':>8} {'pos max':>8} {'hdg RMS':>8} {'hdg max':>8} "
        "(m, m, deg, deg)",
    ]
    rows = [(f"line {k}", v) for k, v in (c.get("windows") or {}).items()]
    rows.append(("run", c))
    for label, v in rows:
        out.append(
            f"{label:>4} {v['n']:>6} {_f(v['position_rms_m'], 8)} {_f(v['position_max_m'], 8)} "
            f"{_f(v['heading_rms_deg'], 8, 3)} {_f(v['heading_max_deg'], 8, 3)}"
        )
    return "\n".join(out)


def _json_safe(obj):
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _json_safe(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_json_safe(v) for v in obj]
    return obj


def to_json(reports: list[RunReport], comparison: dict | None = None) -> str:
    """One JSON object per survey line (with ``run`` when several bags are compared).

    With a ``comparison`` (``compare_estimates`` of run 1 against run 0 with the lines'
    windows) each of run 1's line objects carries its line's entry as
    ``estimate_vs_run0`` (position and heading RMS difference of the EKF estimates).
    """
    objs = []
    for i, rep in enumerate(reports):
        lines = rep.line_dicts(i if len(reports) > 1 else None)
        if comparison is not None and i == 1:
            per = comparison.get("windows") or {}
            for d in lines:
                d["estimate_vs_run0"] = per.get(str(d["number"]))
        objs += lines
    return json.dumps(_json_safe(objs), indent=2)


def write_gap_plan(run: RunData, path) -> str | None:
    """Write the plan re-running ``run``'s gaps to ``path``; the reason when it cannot."""
    from morvarid_guidance.planner import Plan, PlanError, gap_plan

    if run.plan is None:
        return f"{run.bag}: no mission/plan in the bag to re-run gaps of"
    try:
        plan = gap_plan(Plan.from_dict(run.plan), run.gaps)
    except PlanError as exc:
        return f"{run.bag}: {exc}"
    Path(path).write_text(plan.to_json())
    return None


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="morvarid report",
        description="Per-line cross-track statistics (paper Table 3) of a recorded run.",
    )
    ap.add_argument("bag", help="bag directory")
    ap.add_argument("--json", action="store_true", help="JSON: one object per survey line")
    ap.add_argument("--plots", metavar="DIR", help="write PNG plots (Fig. 5, 6, 7) to DIR")
    ap.add_argument("--against", metavar="OTHER_BAG", help="a second run to put side by side")
    ap.add_argument("--lead-in", type=float, default=10.0, help="m left out at each line start")
    ap.add_argument("--lead-out", type=float, default=0.0, help="m left out at each line end")
    ap.add_argument("--corridor", type=float, default=None, help="m either side of a line")
    ap.add_argument("--heading-tol", type=float, default=45.0, help="deg course tolerance")
    ap.add_argument("--min-line-length", type=float, default=50.0,
                    help="no plan in the bag: m a straight run of the track needs to be a line")  # fmt: skip
    ap.add_argument("--max-turn", type=float, default=10.0,
                    help="no plan in the bag: deg the course may turn within a line")  # fmt: skip
    ap.add_argument(
        "--settle",
        type=float,
        default=0.0,
        help="with --against: s of the common span left out of the estimate comparison "
        "(the filters' initialisation)",
    )
    ap.add_argument(
        "--gap-plan",
        metavar="FILE",
        help="write a plan (morvarid.plan/1 JSON) that re-runs the gaps the guidance "
        "reported (planner.gap_plan)",
    )
    ap.add_argument(
        "--frame",
        choices=FRAMES,
        default="port",
        help="sign of the offsets: port (+ port of each line's direction) or fixed "
        "(+ port side of line 1 on every line: North-positive for the Caspian mission, "
        "the paper's Table 3)",
    )
    return ap


def main(argv=None) -> int:
    """``morvarid report BAG [--json] [--plots DIR] [--against OTHER] [--lead-in M]``."""
    args = build_parser().parse_args(argv)
    if args.lead_in < 0 or args.lead_out < 0 or args.settle < 0:
        print("error: --lead-in, --lead-out and --settle must be >= 0", file=sys.stderr)
        return 2
    kw = dict(
        lead_in=args.lead_in,
        lead_out=args.lead_out,
        corridor=args.corridor,
        heading_tol_deg=args.heading_tol,
        frame=args.frame,
    )
    comparison = None
    try:
        seg = dict(min_line_length=args.min_line_length, max_turn_deg=args.max_turn)
        reports = [analyse(load_run(args.bag, **seg), **kw)]
        if args.against:
            reports.append(analyse(load_run(args.against, **seg), **kw))
            comparison = compare_estimates(
                reports[0].run,
                reports[1].run,
                windows=line_windows(reports[0]),
                skip_s=args.settle,
            )
    except bagmod.BagError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    if not any(r.lines for r in reports):
        print("error: no survey lines found in the recorded plan/path", file=sys.stderr)
        return 1
    if args.gap_plan:
        err = write_gap_plan(reports[0].run, args.gap_plan)
        if err:
            print(f"error: {err}", file=sys.stderr)
            return 1
    if args.json:
        print(to_json(reports, comparison))
    else:
        print("\n\n".join(format_report(r) for r in reports))
        if len(reports) == 2:
            print()
            print(format_against(*reports))
            print()
            print(format_comparison(comparison))
    if args.plots:
        from . import plots

        written = plots.write_all(reports, Path(args.plots))
        print(
            "plots: " + ", ".join(str(p) for p in written),
            file=sys.stderr if args.json else sys.stdout,
        )
    return 0
