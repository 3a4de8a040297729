"""Hull parameters of the 3-DOF model (paper Table 2, eq 6-7).

All values SI. Damping follows the paper's design ratios m11/du = 10, m22/dv = 5,
m33/dr = 2 (Table 2 gives "?" for Morvarid's damping) and eq 7 (after Ma 2015) for the
higher orders: d_x2 = 0.2 d_x1, d_x3 = 0.1 d_x1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

MODELS = ("diagonal", "coupled")
RHO_WATER = 1025.0  # kg/m^3, sea water (the Caspian is brackish, about 1010)


@dataclass(frozen=True)
class HullParams:
    """Rigid-body plus added mass, damping and geometry of a twin-thruster USV.

    ``du``, ``dv``, ``dr`` are the linear damping coefficients (kg/s, kg/s, kg m^2/s);
    ``du2``.. the second order (|x| x) and ``du3``.. the third order (x^3) terms.
    ``model`` is ``diagonal`` (the paper's eq 5, diagonal M and D) or ``coupled``
    (Fossen's 3-DOF model with the linear cross damping ``dvr`` = Y_r, the sway force per
    yaw rate, and ``drv`` = N_v, the yaw moment per sway speed, kg m/s: D23 and D32 of
    D, acting as -D nu_r). ``thruster_sep`` is the paper's B (1.2 m on Morvarid): the lever of each thruster is
    B/2. ``thruster_x`` is where the thrusters sit along the hull (m, + forward), used
    only for the yaw moment of a misaligned thruster's side force.
    """

    name: str = "morvarid"
    mass: float = 700.0
    length: float = 3.0
    m11: float = 735.0
    m22: float = 1453.0
    m33: float = 1150.0
    du: float = 73.5
    dv: float = 290.6
    dr: float = 575.0
    du2: float = 0.2 * 73.5
    dv2: float = 0.2 * 290.6
    dr2: float = 0.2 * 575.0
    du3: float = 0.1 * 73.5
    dv3: float = 0.1 * 290.6
    dr3: float = 0.1 * 575.0
    thruster_sep: float = 1.2
    thruster_x: float = -1.2
    model: str = "diagonal"
    dvr: float = 0.0
    drv: float = 0.0

    def validate(self) -> None:
        if self.model not in MODELS:
            raise ValueError(f"hull model must be one of {MODELS}, got {self.model!r}")
        if self.model == "diagonal" and (self.dvr != 0.0 or self.drv != 0.0):
            raise ValueError("the diagonal model has no cross damping: dvr = drv = 0")
        for name in ("dvr", "drv"):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f"hull cross damping {name} must be finite")
        for name in ("m11", "m22", "m33", "length", "thruster_sep"):
            if not getattr(self, name) > 0:
                raise ValueError(f"hull parameter {name} must be > 0, got {getattr(self, name)}")
        for name in ("du", "dv", "dr", "du2", "dv2", "dr2", "du3", "dv3", "dr3"):
            if getattr(self, name) < 0:
                raise ValueError(f"hull damping {name} must be >= 0, got {getattr(self, name)}")


def with_design_damping(p: HullParams, ratios=(10.0, 5.0, 2.0), k2=0.2, k3=0.1) -> HullParams:
    """Damping from the paper's design ratios m11/du, m22/dv, m33/dr and eq 7."""
    du, dv, dr = p.m11 / ratios[0], p.m22 / ratios[1], p.m33 / ratios[2]
    return replace(
        p,
        du=du,
        dv=dv,
        dr=dr,
        du2=k2 * du,
        dv2=k2 * dv,
        dr2=k2 * dr,
        du3=k3 * du,
        dv3=k3 * dv,
        dr3=k3 * dr,
    )


MORVARID = HullParams()

# Table 2's other USVs (test cases for the model). Higher orders from eq 7 as for Morvarid.
# Table 2 gives masses, added masses and linear damping only; the thruster geometry
# (thruster_sep, thruster_x) of both, and Kjerstad's mass and length (printed "-"), are
# placeholders of a plausible size: they do not enter eq 5 (mass, length) or only scale
# the yaw moment of eq 4 (thruster_sep).
MUSKE_2008 = HullParams(
    name="muske_ashrafiuon_2008",
    mass=1.61,
    length=0.4,
    m11=1.69,
    m22=1.8,
    m33=0.027,
    du=2.22,
    dv=13.4,
    dr=0.05,
    du2=0.2 * 2.22,
    dv2=0.2 * 13.4,
    dr2=0.2 * 0.05,
    du3=0.1 * 2.22,
    dv3=0.1 * 13.4,
    dr3=0.1 * 0.05,
    thruster_sep=0.2,
    thruster_x=-0.15,
)
KJERSTAD_2009 = HullParams(
    name="kjerstad_2009",
    mass=23.8,
    length=1.2,
    m11=25.8,
    m22=33.8,
    m33=2.7,
    du=2.0,
    dv=7.0,
    dr=0.5,
    du2=0.4,
    dv2=1.4,
    dr2=0.1,
    du3=0.2,
    dv3=0.7,
    dr3=0.05,
    thruster_sep=0.4,
    thruster_x=-0.5,
)

# Morvarid with cross damping that makes straight running directionally stable up to
# 1.84 m/s (``dynamics.critical_speed``), above the 1.1-1.5 m/s survey speeds: a twin
# hull is, the diagonal model is not above 0.56 m/s. Stronger N_v (-2000 kg m/s: stable
# to 2.9 m/s) made the hull turn at under 3 deg/s with 110 N of thrust difference. The
# values are a design choice, not measured ones: ``morvarid identify`` measures them.
MORVARID_COUPLED = HullParams(name="morvarid_coupled", model="coupled", dvr=50.0, drv=-1200.0)

HULLS = {p.name: p for p in (MORVARID, MUSKE_2008, KJERSTAD_2009, MORVARID_COUPLED)}

# the fields a hull file (``hull.yaml``, ``morvarid identify --out``) may set
HULL_FIELDS = tuple(f.name for f in fields(HullParams))


def hull_to_dict(p: HullParams) -> dict:
    """The hull's fields as plain numbers and strings (a hull file's ``hull`` block)."""
    return {k: getattr(p, k) for k in HULL_FIELDS}


def load_hull_file(path) -> HullParams:
    """A hull from a YAML file with a ``hull:`` mapping of HullParams fields (missing
    fields keep Morvarid's defaults); the output of ``morvarid identify``."""
    import yaml

    with open(path, encoding="utf-8") as fh:
        doc = yaml.safe_load(fh) or {}
    block = doc.get("hull", doc) if isinstance(doc, dict) else None
    if not isinstance(block, dict):
        raise ValueError(f"{path}: no 'hull' mapping")
    unknown = sorted(set(block) - set(HULL_FIELDS))
    if unknown:
        raise ValueError(f"{path}: unknown hull fields {unknown}")
    vals = {k: (str(v) if k in ("name", "model") else float(v)) for k, v in block.items()}
    hull = replace(MORVARID, **vals)
    hull.validate()
    return hull


def resolve_hull(name_or_path: str) -> HullParams:
    """A named hull of ``HULLS`` or, for a ``.yaml``/``.yml`` path, the hull in that file
    (the ``hull`` parameter of the simulator, EKF, guidance and mixer)."""
    if name_or_path in HULLS:
        return HULLS[name_or_path]
    if str(name_or_path).endswith((".yaml", ".yml")):
        return load_hull_file(name_or_path)
    raise ValueError(
        f"hull must be one of {sorted(HULLS)} or a hull .yaml file, got {name_or_path!r}"
    )


def added_mass_eq6(
    mass: float, length: float, depth: float, beam: float, width: float, rho: float = RHO_WATER
) -> tuple[float, float, float]:
    """Eq 6 (after Muske 2008): (m11, m22, m33) from the hull's dimensions.

    m11 = 1.05 m; m22 = m + 0.5 rho pi D^2 L;
    m33 = (m (L^2 + W^2) + 0.5 (0.1 m B^2 + rho pi D^2 L^3)) / 12.

    Discrepancy: with Morvarid's stated numbers (m 700 kg, L 3 m, D 0.8 m) eq 6 gives
    m22 of about 3791 kg (sea water, rho 1025; 3716 kg at rho 1000), not Table 2's
    1453 kg. Table 2's values are the
    ones the paper simulated with, so they are the defaults (``MORVARID``); this helper
    is kept for hulls with no identified values and the test documents the gap.
    """
    m11 = 1.05 * mass
    m22 = mass + 0.5 * rho * math.pi * depth**2 * length
    m33 = (
        mass * (length**2 + width**2)
        + 0.5 * (0.1 * mass * beam**2 + rho * math.pi * depth**2 * length**3)
    ) / 12.0
    return m11, m22, m33
