"""The foxglove_node's parameters (pure)."""

from __future__ import annotations

import ipaddress
import math
from dataclasses import dataclass

from morvarid_common.config import param


@dataclass(frozen=True)
class FoxgloveConfig:
    address: str = param("127.0.0.1", "loopback address to serve on (anything else is refused)")
    port: int = param(8765, "WebSocket port (Foxglove's default 8765; 0 = a free one)")
    scene_rate: float = param(2.0, "Hz of the scene, the track and the plan (late joiners)")
    track_spacing: float = param(0.5, "m between the kept points of the track and trail")
    max_track_points: int = param(5000, "track points kept at most (oldest dropped)")
    simulated: bool = param(False, "the graph is simulated (sim profile): every channel says so")

    def validate(self) -> None:
        try:
            loopback = ipaddress.ip_address(self.address).is_loopback
        except ValueError:
            loopback = self.address == "localhost"
        if not loopback:
            raise ValueError(
                f"address {self.address!r}: the Foxglove server is read-only but unauthenticated, "
                "so it serves on loopback only (reach it from elsewhere through an SSH tunnel)"
            )
        if not 0 <= self.port <= 65535:
            raise ValueError(f"port must be 0..65535, got {self.port}")
        for name in ("scene_rate", "track_spacing"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be finite and > 0, got {v}")
        if self.max_track_points < 2:
            raise ValueError("max_track_points must be >= 2")
