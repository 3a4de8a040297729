"""PNG figures of a survey run, in the shape of the paper's Fig. 5, 6 and 7.

- ``track.png`` (Fig. 5): the planned path and survey lines, the boat's estimated
  track and, in simulation, the true track; the samples used for the statistics are
  drawn darker. One panel per run.
- ``timeseries.png`` (Fig. 6): surge speed u, yaw rate r, heading psi, thrusts T_port
  and T_stbd and the yaw moment tau_r = (T_stbd - T_port) B/2 (paper eq 4 with ENU
  signs, ``morvarid_model.dynamics.thrust_to_tau``) against time.
- ``sd_per_line.png`` (Fig. 7): the SD of the cross-track error per line and run
  (grouped bars when two runs are compared).

Matplotlib with the Agg backend (no display). Simulated runs say so in every title.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _title(rep) -> str:
    run = rep.run
    return f"{run.name} ({'simulated' if run.simulated else run.source})"


def track_figure(reports, path: Path) -> Path:
    plt = _plt()
    n = len(reports)
    fig, axes = plt.subplots(1, n, figsize=(7 * n, 6), squeeze=False)
    for ax, rep in zip(axes[0], reports, strict=True):
        run = rep.run
        if len(run.path_points):
            ax.plot(run.path_points[:, 0], run.path_points[:, 1], ":", color="0.5", lw=1,
                    label="planned path")  # fmt: skip
        for k, line in enumerate(run.lines):
            ax.plot([line.start[0], line.end[0]], [line.start[1], line.end[1]], "-",
                    color="0.3", lw=2, label="survey lines" if k == 0 else None)  # fmt: skip
            ax.annotate(f"{line.index + 1} {line.label}", line.start, fontsize=8,
                        xytext=(3, 3), textcoords="offset points")  # fmt: skip
        if run.truth is not None:
            ax.plot(run.truth.x, run.truth.y, "-", color="tab:green", lw=0.8,
                    label="true track (simulated)")  # fmt: skip
        est = run.est
        ax.plot(est.x, est.y, "-", color="tab:blue", lw=0.8, alpha=0.6, label="EKF estimate")
        used = np.zeros(len(est), dtype=bool)
        for ln in rep.lines:
            if ln.mask is not None:
                used |= ln.mask
        ax.plot(est.x[used], est.y[used], ".", color="tab:red", ms=1.5,
                label=f"used for statistics (lead-in {rep.lead_in:g} m)")  # fmt: skip
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("East (m)")
        ax.set_ylabel("North (m)")
        ax.set_title(f"Track over plan: {_title(rep)}")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc="best")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _tau_r(run):
    from morvarid_model.dynamics import thrust_to_tau
    from morvarid_model.params import HullParams

    if "t_port" not in run.series or "t_stbd" not in run.series:
        return None
    tp, vp = run.series["t_port"]
    ts, vs = run.series["t_stbd"]
    if tp.size < 1 or ts.size < 1:
        return None
    vs_at = np.interp(tp, ts, vs)
    p = HullParams()
    tau_r = np.array([thrust_to_tau(a, b, p)[2] for a, b in zip(vp, vs_at, strict=True)])
    return tp, tau_r


def timeseries_figure(reports, path: Path) -> Path:
    plt = _plt()
    fig, axes = plt.subplots(6, 1, figsize=(10, 13), sharex=True)
    styles = ["-", "--"]
    for k, rep in enumerate(reports):
        run = rep.run
        est = run.est
        t = est.t - run.t0
        tag = _title(rep)
        ls = styles[k % 2]
        axes[0].plot(t, est.u, ls, lw=0.8, label=tag)
        axes[1].plot(t, np.degrees(est.r), ls, lw=0.8, label=tag)
        psi = np.degrees(np.unwrap(est.psi))
        if psi.size:
            psi -= 360.0 * np.round(psi[0] / 360.0)
        axes[2].plot(t, psi, ls, lw=0.8, label=tag)
        for name, ax in (("t_port", axes[3]), ("t_stbd", axes[4])):
            if name in run.series:
                ts, vs = run.series[name]
                ax.plot(ts - run.t0, vs, ls, lw=0.8, label=tag)
        tr = _tau_r(run)
        if tr is not None:
            axes[5].plot(tr[0] - run.t0, tr[1], ls, lw=0.8, label=f"{tag}: eq 4 from thrusts")
        if "tau_r_cmd" in run.series:
            tc, vc = run.series["tau_r_cmd"]
            axes[5].plot(tc - run.t0, vc, ":", lw=0.8, label=f"{tag}: commanded")
    labels = ["u (m/s)", "r (deg/s)", "psi (deg, ENU)", "T_port (N)", "T_stbd (N)",
              "tau_r (N m)"]  # fmt: skip
    for ax, lab in zip(axes, labels, strict=True):
        ax.set_ylabel(lab)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="upper right")
    axes[-1].set_xlabel("time (s)")
    axes[0].set_title("Time series: " + " vs ".join(_title(r) for r in reports))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def sd_figure(reports, path: Path) -> Path:
    plt = _plt()
    fig, ax = plt.subplots(figsize=(8, 4.5))
    indices = sorted({ln.index for rep in reports for ln in rep.lines})
    width = 0.8 / max(1, len(reports))
    x = np.arange(len(indices), dtype=float)
    for k, rep in enumerate(reports):
        by = {ln.index: ln for ln in rep.lines}
        sd = [by[i].estimate.sd if i in by else np.nan for i in indices]
        ax.bar(x + (k - (len(reports) - 1) / 2) * width, sd, width, label=_title(rep))
        if rep.overall_truth is not None:
            tsd = [by[i].truth.sd if i in by and by[i].truth else np.nan for i in indices]
            ax.plot(x + (k - (len(reports) - 1) / 2) * width, tsd, "k_", ms=14,
                    label=f"{_title(rep)}: true track")  # fmt: skip
    dirs = {}
    for rep in reports:
        for ln in rep.lines:
            dirs.setdefault(ln.index, ln.direction)
    ax.set_xticks(x, [f"line {i + 1}\n{dirs[i]}" for i in indices])
    ax.set_ylabel("SD of cross-track error (m)")
    ax.set_title("SD per line and run")
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def write_all(reports, out_dir: Path) -> list[Path]:
    """Write the three figures for one run (or two runs side by side) into ``out_dir``."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    return [
        track_figure(reports, out_dir / "track.png"),
        timeseries_figure(reports, out_dir / "timeseries.png"),
        sd_figure(reports, out_dir / "sd_per_line.png"),
    ]
