"""Morvarid 3-DOF Fossen hull model, thrusters, environment, seabed and battery (pure numpy)."""
