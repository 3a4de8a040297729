# SIMULATED: a buoy on line 1 and one on line 2 of the paper's Caspian mission
obstacles:
  - {circle: [75.0, 0.3, 0.5], name: buoy 1, kind: buoy}
  - {circle: [60.0, 24.8, 0.5], name: buoy 2, kind: buoy}
