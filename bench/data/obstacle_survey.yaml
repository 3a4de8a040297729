# A short survey for bench/bench_avoidance.py (issue 17): three 80 m lines 20 m apart
# in the map's ENU frame about the Caspian datum, 1.1 m/s, 10 m lead-in, 5 m lead-out.
# SIMULATED: the obstacles it meets are in obstacle_*.yaml beside it.
mission:
  name: bench_obstacles
  frame: enu
  corners:
    - [0.0, 0.0]
    - [80.0, 0.0]
    - [80.0, 40.0]
    - [0.0, 40.0]
  line_spacing: 20.0
  point_spacing: 1.0
  speed: 1.1
  line_direction: longest_edge
  turn_style: auto
  lead_in: 10.0
  lead_out: 5.0
