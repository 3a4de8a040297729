# SIMULATED obstacles for `morvarid launch sim --obstacles FILE` (docs/design/obstacles.md):
# map ENU metres about the datum; circles [x, y, radius] (velocity [vx, vy] m/s for a
# moving vessel), polygons [[x, y], ...]. The shore is wherever the simulated seabed is
# at or above the hull draft (sim_hull hull_draft), not listed here.
obstacles:
  - {circle: [20.0, 0.0, 0.6], name: buoy, kind: buoy}
  - {circle: [60.0, 30.0, 3.0], name: moored boat, kind: vessel}
  - {circle: [-40.0, 60.0, 2.5], velocity: [0.8, 0.0], name: crossing boat, kind: vessel}
  - {polygon: [[100.0, -10.0], [110.0, -10.0], [110.0, 25.0], [100.0, 25.0]], name: pier}
