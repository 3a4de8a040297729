"""The vessel configuration file: where the sensors are and how the sounders are set.

Design notes: ``docs/design/bathy.md``, section ``morvarid_bathy.vessel``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from pathlib import Path

import yaml

POSITION_REFERENCES = ("antenna", "base_link")
SOUND_SPEED_SOURCES = ("mtw", "profile", "set")
WATER_LEVEL_SOURCES = ("constant", "gauge")
DRAFT_LEVER_TOLERANCE = 0.01  # m


class VesselConfigError(ValueError):
    """A vessel configuration file that cannot be used as it is."""


def _finite(name: str, value: float) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:
        raise VesselConfigError(f"{name} must be a number, got {value!r}") from exc
    if not math.isfinite(v):
        raise VesselConfigError(f"{name} must be finite, got {value!r}")
    return v


def _vec3(name: str, value) -> tuple[float, float, float]:
    if not isinstance(value, list | tuple) or len(value) != 3:
        raise VesselConfigError(f"{name} must be [x, y, z] in base_link, got {value!r}")
    return tuple(_finite(f"{name}[{i}]", v) for i, v in enumerate(value))  # type: ignore[return-value]


@dataclass(frozen=True)
class Transducer:
    """One single-beam echo sounder and its transducer."""

    name: str
    lever_arm: tuple[float, float, float]
    draft: float
    latency: float = 0.0
    published_offset: float = 0.0
    set_sound_speed: float = 1500.0
    beam_width_deg: float = 8.0
    # a-priori 1-sigma sounder uncertainty: sqrt(a^2 + (b d)^2), m
    sigma_a: float = 0.02
    sigma_b: float = 0.001
    min_range: float = 0.3  # m below the transducer: shallower is flagged (range gate)
    max_range: float = 100.0  # m below the transducer: deeper is flagged

    def validate(self, waterline_z: float) -> None:
        where = f"transducers.{self.name}"
        if not self.name or not self.name.replace("_", "").isalnum():
            raise VesselConfigError(f"transducer name {self.name!r} is not a topic name part")
        if self.draft < 0:
            raise VesselConfigError(f"{where}.draft must be >= 0 (below the waterline)")
        if abs((waterline_z - self.lever_arm[2]) - self.draft) > DRAFT_LEVER_TOLERANCE:
            raise VesselConfigError(
                f"{where}: draft {self.draft} m and lever arm z {self.lever_arm[2]} m disagree "
                f"(waterline_z {waterline_z} m gives a draft of "
                f"{waterline_z - self.lever_arm[2]:.3f} m); measure them again"
            )
        if not 0 <= self.latency < 2.0:
            raise VesselConfigError(f"{where}.latency must be in [0, 2) s, got {self.latency}")
        if not 1300.0 <= self.set_sound_speed <= 1700.0:
            raise VesselConfigError(f"{where}.set_sound_speed {self.set_sound_speed} m/s")
        if not 0 < self.beam_width_deg < 90:
            raise VesselConfigError(f"{where}.beam_width_deg must be in (0, 90)")
        if self.sigma_a < 0 or self.sigma_b < 0:
            raise VesselConfigError(f"{where}: sigma_a and sigma_b must be >= 0")
        if not 0 <= self.min_range < self.max_range:
            raise VesselConfigError(f"{where}: need 0 <= min_range < max_range")


@dataclass(frozen=True)
class SoundSpeed:
    """Where the mean sound speed of the water column comes from."""

    source: str = "mtw"  # mtw: surface temperature + salinity (TEOS-10); profile; set
    salinity_psu: float = 35.0  # practical salinity for the TEOS-10 sound speed
    profile_file: str = ""  # CSV depth_m,sound_speed_mps (source: profile)
    fallback_temperature_c: float = float("nan")  # used when no MTW arrives; nan = none
    sigma_sound_speed: float = 0.5  # m/s, 1 sigma, of the mean sound speed (a-priori)

    def validate(self) -> None:
        if self.source not in SOUND_SPEED_SOURCES:
            raise VesselConfigError(f"sound_speed.source must be one of {SOUND_SPEED_SOURCES}")
        if not 0 <= self.salinity_psu <= 42:
            raise VesselConfigError("sound_speed.salinity_psu must be in [0, 42]")
        if self.source == "profile" and not self.profile_file:
            raise VesselConfigError("sound_speed.source: profile needs profile_file")
        if self.sigma_sound_speed < 0:
            raise VesselConfigError("sound_speed.sigma_sound_speed must be >= 0")


@dataclass(frozen=True)
class WaterLevel:
    """Reduction of depths below the water surface to the chart datum."""

    datum: str = "water level at survey time (no reduction)"
    source: str = "constant"  # constant | gauge (CSV time_s,level_m above the datum)
    constant: float = 0.0  # m, water surface above the chart datum
    gauge_file: str = ""
    sigma: float = 0.02  # m, 1 sigma of the water level

    def validate(self) -> None:
        if not self.datum.strip():
            raise VesselConfigError("water_level.datum must name the chart datum")
        if self.source not in WATER_LEVEL_SOURCES:
            raise VesselConfigError(f"water_level.source must be one of {WATER_LEVEL_SOURCES}")
        if self.source == "gauge" and not self.gauge_file:
            raise VesselConfigError("water_level.source: gauge needs gauge_file")
        if self.sigma < 0:
            raise VesselConfigError("water_level.sigma must be >= 0")


@dataclass(frozen=True)
class Budget:
    """A-priori 1-sigma uncertainties of the parts the measurements do not carry."""

    draft: float = 0.02  # m
    squat: float = 0.02  # m
    heave: float = 0.05  # m (when heave is measured, or its absence when it is not)
    latency: float = 0.01  # s
    lever_arm: float = 0.02  # m per axis
    horizontal_position: float = 1.0  # m per axis, used when the pose has no covariance
    heading: float = 0.01  # rad, used when the pose has no yaw covariance

    def validate(self) -> None:
        for f in fields(self):
            if not getattr(self, f.name) >= 0:
                raise VesselConfigError(f"budget.{f.name} must be >= 0")


@dataclass(frozen=True)
class SensorMount:
    """An obstacle sensor's mount in base_link: position (m) and yaw (deg, CCW +)."""

    frame_id: str
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    yaw_deg: float = 0.0

    @property
    def xy_yaw(self) -> tuple[float, float, float]:
        """(x, y, yaw rad) in base_link: what a 2-D sensor model needs."""
        return self.xyz[0], self.xyz[1], math.radians(self.yaw_deg)


def _mount(where: str, frame_id: str, value) -> SensorMount:
    """``[x, y, z, yaw_deg]`` -> ``SensorMount``."""
    if not isinstance(value, list | tuple) or len(value) != 4:
        raise VesselConfigError(f"{where} must be [x, y, z, yaw_deg] in base_link, got {value!r}")
    x, y, z, yaw = (_finite(f"{where}[{i}]", v) for i, v in enumerate(value))
    return SensorMount(frame_id, (x, y, z), yaw)


@dataclass(frozen=True)
class VesselConfig:
    name: str
    simulated: bool
    transducers: tuple[Transducer, ...]
    antenna_lever_arm: tuple[float, float, float] = (0.0, 0.0, 0.0)
    position_reference: str = "antenna"
    waterline_z: float = 0.0
    # squat/settlement table: speed through water (m/s) -> transducer sinkage (m, + down)
    squat_speeds: tuple[float, ...] = (0.0,)
    squat_values: tuple[float, ...] = (0.0,)
    sound_speed: SoundSpeed = field(default_factory=SoundSpeed)
    water_level: WaterLevel = field(default_factory=WaterLevel)
    budget: Budget = field(default_factory=Budget)
    # obstacle sensors (issue 17): the 2-D lidar and the ultrasonic ring (0 = bow, clockwise)
    lidar: SensorMount | None = None
    ultrasonic: tuple[SensorMount, ...] = ()
    draft: float = float("nan")  # hull draft, m; nan = the deepest transducer's
    source: str = ""  # the file it was read from

    @property
    def hull_draft(self) -> float:
        """The hull's draft (m): ``vessel.draft``, else the deepest transducer's draft."""
        if math.isfinite(self.draft):
            return self.draft
        return max(t.draft for t in self.transducers)

    def validate(self) -> None:
        if not self.transducers:
            raise VesselConfigError("a vessel needs at least one transducer")
        names = [t.name for t in self.transducers]
        if len(set(names)) != len(names):
            raise VesselConfigError(f"transducer names must be unique: {names}")
        for t in self.transducers:
            t.validate(self.waterline_z)
        if self.position_reference not in POSITION_REFERENCES:
            raise VesselConfigError(f"position_reference must be one of {POSITION_REFERENCES}")
        if len(self.squat_speeds) != len(self.squat_values) or not self.squat_speeds:
            raise VesselConfigError("squat.speeds and squat.values must have the same length")
        if any(b <= a for a, b in zip(self.squat_speeds, self.squat_speeds[1:], strict=False)):
            raise VesselConfigError("squat.speeds must increase")
        self.sound_speed.validate()
        self.water_level.validate()
        self.budget.validate()

    def transducer(self, name: str) -> Transducer:
        for t in self.transducers:
            if t.name == name:
                return t
        raise KeyError(f"no transducer {name!r} in the vessel file (have {self.names})")

    @property
    def names(self) -> list[str]:
        return [t.name for t in self.transducers]

    def reference_lever_arm(self) -> tuple[float, float, float]:
        """Lever arm of the point whose position ``odometry/filtered`` gives."""
        if self.position_reference == "antenna":
            return self.antenna_lever_arm
        return (0.0, 0.0, 0.0)


def _take(d: dict, where: str, allowed: set[str]) -> dict:
    if d is None:
        return {}
    if not isinstance(d, dict):
        raise VesselConfigError(f"{where} must be a mapping, got {type(d).__name__}")
    unknown = set(d) - allowed
    if unknown:
        raise VesselConfigError(
            f"{where}: unknown keys {sorted(unknown)} (allowed {sorted(allowed)})"
        )
    return d


def _section(cls, d: dict, where: str):
    names = {f.name for f in fields(cls)}
    d = _take(d, where, names)
    kwargs = {}
    for f in fields(cls):
        if f.name not in d:
            continue
        v = d[f.name]
        if f.type in ("float", float):
            v = _finite(f"{where}.{f.name}", v) if f.name != "fallback_temperature_c" else float(v)
        elif f.type in ("str", str):
            v = str(v)
        kwargs[f.name] = v
    return cls(**kwargs)


def from_dict(doc: dict, source: str = "") -> VesselConfig:
    """Build and validate a ``VesselConfig`` from the YAML document ``doc``."""
    top = _take(
        doc,
        "vessel file",
        {
            "vessel", "gnss_antenna", "transducers", "squat", "sound_speed", "water_level",
            "budget", "lidar", "ultrasonic",
        },
    )  # fmt: skip
    v = _take(
        top.get("vessel"),
        "vessel",
        {"name", "simulated", "position_reference", "waterline_z", "draft"},
    )
    if "name" not in v:
        raise VesselConfigError("vessel.name is required")
    if not isinstance(v.get("simulated"), bool):
        raise VesselConfigError("vessel.simulated must be true or false (label simulated data)")
    ant = _take(top.get("gnss_antenna"), "gnss_antenna", {"lever_arm"})
    tds = top.get("transducers")
    if not isinstance(tds, dict) or not tds:
        raise VesselConfigError("transducers must map each sounder name to its settings")
    tnames = {f.name for f in fields(Transducer)} - {"name"}
    transducers = []
    for name, spec in tds.items():
        spec = _take(spec, f"transducers.{name}", tnames)
        for req in ("lever_arm", "draft"):
            if req not in spec:
                raise VesselConfigError(f"transducers.{name}.{req} is required")
        kw = {
            k: _finite(f"transducers.{name}.{k}", val)
            for k, val in spec.items()
            if k != "lever_arm"
        }
        transducers.append(
            Transducer(
                name=str(name),
                lever_arm=_vec3(f"transducers.{name}.lever_arm", spec["lever_arm"]),
                **kw,
            )
        )
    squat = _take(top.get("squat"), "squat", {"speeds", "values"})
    speeds = tuple(_finite("squat.speeds", s) for s in squat.get("speeds", [0.0]))
    values = tuple(_finite("squat.values", s) for s in squat.get("values", [0.0]))
    lidar, ultrasonic = _obstacle_sensors(top)
    draft = _finite("vessel.draft", v["draft"]) if "draft" in v else float("nan")
    if not (math.isnan(draft) or draft >= 0):
        raise VesselConfigError(f"vessel.draft must be >= 0, got {draft}")
    cfg = VesselConfig(
        name=str(v["name"]),
        simulated=bool(v["simulated"]),
        transducers=tuple(transducers),
        antenna_lever_arm=_vec3("gnss_antenna.lever_arm", ant.get("lever_arm", [0.0, 0.0, 0.0])),
        position_reference=str(v.get("position_reference", "antenna")),
        waterline_z=_finite("vessel.waterline_z", v.get("waterline_z", 0.0)),
        squat_speeds=speeds,
        squat_values=values,
        sound_speed=_section(SoundSpeed, top.get("sound_speed"), "sound_speed"),
        water_level=_section(WaterLevel, top.get("water_level"), "water_level"),
        budget=_section(Budget, top.get("budget"), "budget"),
        lidar=lidar,
        ultrasonic=ultrasonic,
        draft=draft,
        source=source,
    )
    cfg.validate()
    return cfg


def _obstacle_sensors(top: dict) -> tuple[SensorMount | None, tuple[SensorMount, ...]]:
    """The ``lidar: {frame_id, mount}`` and ``ultrasonic: {mounts: [...]}`` sections."""
    lidar = None
    if top.get("lidar") is not None:
        d = _take(top["lidar"], "lidar", {"frame_id", "mount"})
        if "mount" not in d:
            raise VesselConfigError("lidar.mount is required ([x, y, z, yaw_deg])")
        lidar = _mount("lidar.mount", str(d.get("frame_id", "lidar_link")), d["mount"])
    ring: list[SensorMount] = []
    if top.get("ultrasonic") is not None:
        d = _take(top["ultrasonic"], "ultrasonic", {"frame_prefix", "mounts"})
        prefix = str(d.get("frame_prefix", "ultrasonic"))
        mounts = d.get("mounts") or []
        if not isinstance(mounts, list):
            raise VesselConfigError("ultrasonic.mounts must be a list of [x, y, z, yaw_deg]")
        for i, m in enumerate(mounts):
            ring.append(_mount(f"ultrasonic.mounts[{i}]", f"{prefix}_{i}_link", m))
    return lidar, tuple(ring)


def load(path) -> VesselConfig:
    """Read a vessel file; relative file names inside it are relative to the file."""
    p = Path(path)
    try:
        doc = yaml.safe_load(p.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise VesselConfigError(f"{p}: cannot read the vessel file ({exc})") from exc
    cfg = from_dict(doc or {}, source=str(p))
    # resolve the profile and gauge files next to the vessel file
    import dataclasses

    ss, wl = cfg.sound_speed, cfg.water_level
    if ss.profile_file and not Path(ss.profile_file).is_absolute():
        ss = dataclasses.replace(ss, profile_file=str(p.parent / ss.profile_file))
    if wl.gauge_file and not Path(wl.gauge_file).is_absolute():
        wl = dataclasses.replace(wl, gauge_file=str(p.parent / wl.gauge_file))
    return dataclasses.replace(cfg, sound_speed=ss, water_level=wl)


def default_path() -> Path:
    """The simulated boat's vessel file shipped with the package."""
    from morvarid_common.paths import config_file

    return config_file("morvarid_bathy", "vessel_sim.yaml")
