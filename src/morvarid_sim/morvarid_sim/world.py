"""The simulator's obstacle world: the obstacle file, the shore and the sensors (pure).

``make_world(cfg, seabed)`` builds them from a ``SimConfig`` (None without an
``obstacles_file``); sim_hull_node publishes what they see.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .config import SimConfig, lidar_params, parse_mounts, ultrasonic_params
from .obstacle_sensors import Lidar, ShoreMap, UltrasonicRing


@dataclass
class ObstacleWorld:
    """The simulator's obstacles, shore and obstacle sensors (``make_world``)."""

    obstacles: list
    shore: ShoreMap
    lidar: Lidar
    ring: UltrasonicRing
    lidar_frame: str
    ring_frames: list[str]
    scans: int = 0
    echoes: int = 0


def make_world(cfg: SimConfig, seabed) -> ObstacleWorld | None:
    """The world of ``cfg.obstacles_file`` (a path, or a name in morvarid_sim/config/;
    None when it is ''), with the config's mounts."""
    if not cfg.obstacles_file:
        return None
    from pathlib import Path

    from morvarid_common.obstacles import load_obstacles
    from morvarid_common.paths import config_file

    path = Path(cfg.obstacles_file)
    if not path.exists() and path.name == cfg.obstacles_file:  # a name in config/
        path = config_file("morvarid_sim", cfg.obstacles_file)
    x, y, _, yaw = cfg.lidar_mount
    mounts = parse_mounts(cfg.ultrasonic_mounts)
    seed = cfg.noise_seed
    return ObstacleWorld(
        obstacles=load_obstacles(path),
        shore=ShoreMap(seabed, cfg.hull_draft),
        lidar=Lidar(
            lidar_params(cfg), (x, y, math.radians(yaw)), np.random.default_rng([seed, 200])
        ),  # fmt: skip
        ring=UltrasonicRing(ultrasonic_params(cfg), mounts, np.random.default_rng([seed, 201])),
        lidar_frame=cfg.lidar_frame,
        ring_frames=[f"ultrasonic_{i}_link" for i in range(len(mounts))],
    )
