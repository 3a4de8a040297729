"""Battery of the simulated boat: an 8 kWh Li-ion pack drained by the thrusters.

Pack: ``cells_series`` NMC cells in series (14S: 42.0 V empty, 50.4 V nominal, 58.8 V
full), capacity ``capacity_wh / nominal_voltage`` Ah (8 kWh -> 158.7 Ah). Open-circuit
voltage vs state of charge from a typical NMC cell curve (``OCV_TABLE``, linear
interpolation); terminal voltage V = OCV(soc) - I R_int.

Design notes: ``docs/design/model.md``, section ``morvarid_model.battery``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .params import RHO_WATER

# NMC cell open-circuit voltage (V) at state of charge 0, 0.05, 0.1, ..., 1 (typical curve)
OCV_SOC = np.array([0.0, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0])
OCV_CELL = np.array([3.00, 3.30, 3.45, 3.55, 3.62, 3.67, 3.72, 3.79, 3.88, 3.97, 4.07, 4.20])
NOMINAL_CELL_V = 3.6


@dataclass(frozen=True)
class BatteryParams:
    capacity_wh: float = 8000.0
    cells_series: int = 14
    internal_resistance: float = 0.03
    initial_soc: float = 1.0
    hotel_power: float = 60.0
    charge_power: float = 0.0
    prop_diameter: float = 0.25
    efficiency: float = 0.5
    rho: float = RHO_WATER

    def validate(self) -> None:
        if not self.capacity_wh > 0:
            raise ValueError("battery capacity_wh must be > 0")
        if self.cells_series < 1:
            raise ValueError("battery cells_series must be >= 1")
        if not 0.0 <= self.initial_soc <= 1.0:
            raise ValueError("battery initial_soc must be in [0, 1]")
        if not 0.0 < self.efficiency <= 1.0:
            raise ValueError("battery efficiency must be in (0, 1]")
        for name in ("internal_resistance", "hotel_power", "charge_power"):
            if getattr(self, name) < 0:
                raise ValueError(f"battery {name} must be >= 0")
        if not self.prop_diameter > 0:
            raise ValueError("prop_diameter must be > 0")

    @property
    def nominal_voltage(self) -> float:
        return NOMINAL_CELL_V * self.cells_series

    @property
    def capacity_ah(self) -> float:
        return self.capacity_wh / self.nominal_voltage


def thruster_power(thrust: float, va: float, p: BatteryParams = BatteryParams()) -> float:
    """Electrical power (W) of one thruster giving ``thrust`` N at advance speed ``va``."""
    t = abs(thrust)
    if t == 0.0:
        return 0.0
    a = math.pi * 0.25 * p.prop_diameter**2
    va = abs(va)
    vi = 0.5 * (-va + math.sqrt(va * va + 2.0 * t / (p.rho * a)))
    return t * (va + vi) / p.efficiency


class Battery:
    """State of charge, terminal voltage and current of the pack."""

    def __init__(self, params: BatteryParams = BatteryParams()):
        params.validate()
        self.params = params
        self.soc = params.initial_soc
        self.current = 0.0
        self.power = 0.0
        self.voltage = self.ocv()

    def ocv(self, soc: float | None = None) -> float:
        """Open-circuit pack voltage (V) at ``soc`` (default: the present one)."""
        s = self.soc if soc is None else soc
        return float(np.interp(s, OCV_SOC, OCV_CELL)) * self.params.cells_series

    @property
    def charge_ah(self) -> float:
        return self.soc * self.params.capacity_ah

    @property
    def depleted(self) -> bool:
        return self.soc <= 0.0

    def step(self, t_port: float, t_stbd: float, va: float, dt: float) -> float:
        """Drain for ``dt`` s at thrusts (N) and speed through water ``va`` (m/s); return V."""
        p = self.params
        pw = thruster_power(t_port, va, p) + thruster_power(t_stbd, va, p) + p.hotel_power
        net = pw - p.charge_power
        v = max(self.voltage, 1e-3)
        i = net / v
        self.soc = min(1.0, max(0.0, self.soc - i * dt / (3600.0 * p.capacity_ah)))
        self.power = pw
        self.current = i
        self.voltage = self.ocv() - i * p.internal_resistance
        return self.voltage
