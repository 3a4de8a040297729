"""The processing chain: recorded sounder depths + pose -> reduced soundings with TPU.

``process(data, vessel, geodesy, qc)`` runs, per sounder, the steps of the modules:
time (ping = stamp - latency), pose at the ping (``georef``), depth below the
transducer and its sound-speed correction (``soundspeed``), position and UTM
(``georef``), the vertical chain to the chart datum (``vertical``), the uncertainty
(``uncertainty``) and the flags (``qc``). Every intermediate value is kept as a column
so that the soundings file shows each correction; nothing is dropped.

The chain is pure (arrays in, arrays out) and deterministic: the same input gives the
same soundings, in the same order (ping time, then the vessel file's sounder order).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import qc as qcmod
from . import soundspeed, uncertainty, vertical
from .georef import AttitudeSeries, Geodesy, PoseSeries, rotate, transducer_positions
from .vessel import VesselConfig


@dataclass
class SurveyData:
    """What a bag (or a live stream) gives the chain; times in s on one clock."""

    pings: dict[str, tuple[np.ndarray, np.ndarray]]  # sounder -> (stamps, published depth)
    pose: PoseSeries
    attitude: AttitudeSeries | None = None
    temperature: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None  # t, C, variance
    fixes: tuple[np.ndarray, np.ndarray] | None = None  # t, NavSatFix status
    heave: tuple[np.ndarray, np.ndarray] | None = None  # t, heave (m, + up)
    simulated: bool = False
    source: str = ""
    notes: list[str] = field(default_factory=list)
    # offsets already in the depths, per sounder, when not the vessel file's
    # published_offset (0 for depths read from the raw DBT/DPT sentences)
    published_offsets: dict[str, float] = field(default_factory=dict)


@dataclass
class Soundings:
    columns: dict[str, np.ndarray]
    sounders: list[str]
    notes: list[str]
    sources: list[str] = field(default_factory=list)  # names of columns["source_index"]

    def __len__(self) -> int:
        return len(self.columns["ping_time"])

    @property
    def clean(self) -> np.ndarray:
        return self.columns["flags"] == 0


def _interp_series(t, ts, vs):
    ts = np.asarray(ts, float)
    vs = np.asarray(vs, float)
    out = np.interp(t, ts, vs)
    return np.where((t >= ts[0]) & (t <= ts[-1]), out, np.nan)


def _fix_flags(t, fixes, max_age: float) -> np.ndarray:
    if fixes is None or len(fixes[0]) == 0:
        return np.zeros(np.shape(t), dtype=bool)
    ft = np.asarray(fixes[0], float)
    order = np.argsort(ft, kind="stable")
    ft = ft[order]
    st = np.asarray(fixes[1], float)[order]
    i = np.searchsorted(ft, t, side="right") - 1
    has = i >= 0
    ii = np.clip(i, 0, len(ft) - 1)
    age = np.where(has, t - ft[ii], np.inf)
    return (age > max_age) | (has & (st[ii] < 0)) | ~has


def process(
    data: SurveyData,
    vessel: VesselConfig,
    geodesy: Geodesy,
    qc: qcmod.QcConfig | None = None,
    water_level: vertical.WaterLevel | None = None,
    profile: soundspeed.SoundSpeedProfile | None = None,
) -> Soundings:
    qc = qc or qcmod.QcConfig()
    qc.validate()
    notes = list(data.notes)
    ss = vessel.sound_speed
    if water_level is None:
        wl = vessel.water_level
        water_level = (
            vertical.WaterLevel.read_csv(wl.gauge_file)
            if wl.source == "gauge"
            else vertical.WaterLevel(wl.constant)
        )
    if ss.source == "profile" and profile is None:
        profile = soundspeed.SoundSpeedProfile.read_csv(ss.profile_file)
    if len(data.pose) < 2:
        raise ValueError("the chain needs at least two odometry samples")
    lever_ref = vessel.reference_lever_arm()
    bud = vessel.budget
    per: list[dict[str, np.ndarray]] = []
    for k, tr in enumerate(vessel.transducers):
        if tr.name not in data.pings:
            notes.append(f"no depths from sounder {tr.name}")
            continue
        stamp, published = (np.asarray(a, float) for a in data.pings[tr.name])
        order = np.argsort(stamp, kind="stable")
        stamp, published = stamp[order], published[order]
        n = len(stamp)
        if n == 0:
            notes.append(f"no depths from sounder {tr.name}")
            continue
        t = stamp - tr.latency
        pose = data.pose.at(t)
        if data.attitude is not None and len(data.attitude.t):
            roll, pitch = data.attitude.at(t)
        else:
            roll, pitch = np.zeros(n), np.zeros(n)
        applied = float(data.published_offsets.get(tr.name, tr.published_offset))
        raw = vertical.below_transducer(published, applied)
        flags = np.zeros(n, dtype=np.int64)
        # --- sound speed
        temp = np.full(n, np.nan)
        temp_var = np.full(n, np.nan)
        c_set = np.full(n, tr.set_sound_speed)
        sigma_c = np.full(n, ss.sigma_sound_speed)
        if ss.source == "set":
            c_mean = c_set.copy()
            below = raw.copy()
        elif ss.source == "mtw":
            if data.temperature is not None and len(data.temperature[0]):
                temp = _interp_series(t, data.temperature[0], data.temperature[1])
                temp_var = _interp_series(t, data.temperature[0], data.temperature[2])
            missing = ~np.isfinite(temp)
            if np.isfinite(ss.fallback_temperature_c):
                temp = np.where(missing, ss.fallback_temperature_c, temp)
                temp_var = np.where(missing, 4.0, temp_var)  # 2 C sigma for a fallback
                missing = ~np.isfinite(temp)
            c_mean = soundspeed.uniform_column_speed(
                np.where(missing, 15.0, temp), ss.salinity_psu, raw + tr.draft,
                geodesy.lat0, geodesy.lon0,
            )  # fmt: skip
            c_mean = np.where(missing, c_set, c_mean)
            flags |= np.where(missing, qcmod.FLAGS["no_sound_speed"], 0)
            dcdt = soundspeed.dc_dt(np.where(missing, 15.0, temp), ss.salinity_psu,
                                    geodesy.lat0, geodesy.lon0)  # fmt: skip
            sigma_c = np.sqrt(sigma_c**2 + dcdt**2 * np.nan_to_num(temp_var, nan=0.0))
            below = raw * c_mean / c_set
        else:
            below, c_mean = profile.depth_from_raw(raw, c_set, tr.draft)
        # --- position
        ex, ny, _ = transducer_positions(pose, tr.lever_arm, lever_ref, roll, pitch)
        no_pose = ~(pose["gap"] <= qc.max_pose_gap)
        ex = np.where(no_pose, np.nan, ex)
        ny = np.where(no_pose, np.nan, ny)
        lat, lon, _ = geodesy.enu_to_geodetic(np.nan_to_num(ex), np.nan_to_num(ny))
        east, north = geodesy.geodetic_to_utm(lat, lon)
        lat, lon = np.where(no_pose, np.nan, lat), np.where(no_pose, np.nan, lon)
        east, north = np.where(no_pose, np.nan, east), np.where(no_pose, np.nan, north)
        # --- vertical
        sq = vertical.squat(pose["speed"], vessel.squat_speeds, vessel.squat_values)
        if data.heave is not None and len(data.heave[0]):
            heave = np.nan_to_num(_interp_series(t, *data.heave), nan=0.0)
        else:
            heave = np.zeros(n)
        rot = rotate(tr.lever_arm, np.zeros(n), pitch, roll)  # attitude only, about base_link
        induced = vertical.induced_heave(tr.lever_arm[2], rot[:, 2])
        wl = water_level.at(t)
        flags |= np.where(np.isfinite(wl), 0, qcmod.FLAGS["no_water_level"])
        z_ws, z_cd = vertical.reduce(below, tr.draft, sq, heave, induced, np.nan_to_num(wl))
        z_cd = np.where(np.isfinite(wl), z_cd, np.nan)
        # --- uncertainty
        sig_v, _ = uncertainty.vertical_sigma(
            below, a=tr.sigma_a, b=tr.sigma_b, sigma_c=sigma_c, c=c_mean, draft=bud.draft,
            squat=bud.squat, heave=bud.heave, water_level=vessel.water_level.sigma,
        )  # fmt: skip
        pos_sig = uncertainty.position_sigma(
            pose["var_x"], pose["var_y"], pose["cov_xy"], bud.horizontal_position
        )
        var_yaw = pose["var_yaw"]
        sigma_yaw = np.where(
            np.isfinite(var_yaw) & (var_yaw > 0), np.sqrt(np.abs(var_yaw)), bud.heading
        )
        lever_b = np.asarray(tr.lever_arm[:2], float) - np.asarray(lever_ref[:2], float)
        sig_h, _ = uncertainty.horizontal_sigma(
            var_x=pose["var_x"], var_y=pose["var_y"], cov_xy=pose["cov_xy"],
            fallback=bud.horizontal_position, yaw=pose["yaw"], lever_x=float(lever_b[0]),
            lever_y=float(lever_b[1]), sigma_yaw=sigma_yaw, lever_sigma=bud.lever_arm,
            speed=pose["speed"], sigma_latency=bud.latency,
        )  # fmt: skip
        tvu = uncertainty.tvu95(sig_v)
        thu = uncertainty.thu95(sig_h)
        # --- flags that need only this sounder
        rng = ~((raw >= tr.min_range) & (raw <= tr.max_range))
        flags |= np.where(rng, qcmod.FLAGS["range"], 0)
        flags |= np.where(no_pose, qcmod.FLAGS["no_pose"], 0)
        flags |= np.where(pos_sig > qc.max_pose_sigma, qcmod.FLAGS["pose_cov"], 0)
        flags |= np.where(_fix_flags(t, data.fixes, qc.max_fix_age), qcmod.FLAGS["gnss"], 0)
        usable = ~rng & np.isfinite(z_cd)
        spike, double, med = qcmod.along_track(z_cd, tvu, usable, qc)
        flags |= np.where(spike, qcmod.FLAGS["spike"], 0)
        flags |= np.where(double, qcmod.FLAGS["double_echo"], 0)
        per.append(
            {
                "sounder_index": np.full(n, k, dtype=np.int64),
                "stamp": stamp,
                "ping_time": t,
                "published_depth": published,
                "published_offset": np.full(n, applied),
                "raw_below_transducer": raw,
                "temperature_c": temp,
                "sound_speed_set": c_set,
                "sound_speed_mean": c_mean,
                "sound_speed_correction": below - raw,
                "below_transducer": below,
                "draft": np.full(n, tr.draft),
                "squat": sq,
                "heave": heave,
                "induced_heave": induced,
                "depth_below_surface": z_ws,
                "water_level": wl,
                "depth": z_cd,
                "east_map": ex,
                "north_map": ny,
                "lat": lat,
                "lon": lon,
                "easting": east,
                "northing": north,
                "yaw_deg": np.degrees(pose["yaw"]),
                "roll_deg": np.degrees(roll),
                "pitch_deg": np.degrees(pitch),
                "speed": pose["speed"],
                "pose_gap": pose["gap"],
                "pose_sigma": pos_sig,
                "tvu95": tvu,
                "thu95": thu,
                "along_track_median": med,
                "disagree_residual": np.full(n, np.nan),
                "flags": flags,
            }
        )
    if not per:
        raise ValueError("no soundings: none of the vessel file's sounders has depths")
    _disagreement(per, vessel, qc)
    cols = {k: np.concatenate([p[k] for p in per]) for k in per[0]}
    order = np.lexsort((cols["sounder_index"], cols["ping_time"]))
    cols = {k: v[order] for k, v in cols.items()}
    names = [vessel.transducers[i].name for i in range(len(vessel.transducers))]
    return Soundings(cols, names, notes)


def _disagreement(per, vessel: VesselConfig, qc: qcmod.QcConfig) -> None:
    """Port/centre/starboard check on the epochs all of them sounded (in place)."""
    if len(per) < 3:
        return
    idx = [int(p["sounder_index"][0]) for p in per]
    ys = np.array([vessel.transducers[i].lever_arm[1] for i in idx])
    order = np.argsort(ys)  # stbd (most negative y) first
    outer_lo, outer_hi = per[order[0]], per[order[-1]]
    ref = per[order[len(order) // 2]]
    table = qcmod.epochs([ref["ping_time"]] + [p["ping_time"] for p in per], qc.epoch_tolerance)[
        :, 1:
    ]
    ok_rows = np.all(table >= 0, axis=1)
    if not ok_rows.any():
        return
    tab = table[ok_rows]
    depths = np.column_stack([per[j]["depth"][tab[:, j]] for j in range(len(per))])
    tvus = np.column_stack([per[j]["tvu95"][tab[:, j]] for j in range(len(per))])
    usable = np.column_stack(
        [(per[j]["flags"][tab[:, j]] & qcmod.FLAGS["range"]) == 0 for j in range(len(per))]
    ) & np.isfinite(depths)
    # local across-track slope from the outer sounders' along-track medians
    t_ref = ref["ping_time"][ok_rows]
    m_hi = np.interp(t_ref, outer_hi["ping_time"], outer_hi["along_track_median"])
    m_lo = np.interp(t_ref, outer_lo["ping_time"], outer_lo["along_track_median"])
    span = ys[order[-1]] - ys[order[0]]
    slope = (m_hi - m_lo) / span if span > 0 else np.zeros(len(t_ref))
    flag, resid = qcmod.disagreement(depths, tvus, usable, ys, slope, qc)
    for j in range(len(per)):
        rows = tab[:, j]
        per[j]["disagree_residual"][rows] = resid[:, j]
        per[j]["flags"][rows] |= np.where(flag[:, j], qcmod.FLAGS["disagree"], 0)
