# A short survey for bench/bench_graph.py (the speed-up part): two 60 m lines 15 m
# apart in the map's ENU frame about the Caspian datum, West->East then back, 1.1 m/s,
# with the planner's usual 10 m lead-in and 5 m lead-out. About 4.5 min of simulated
# time from the sim profile's start point (-20, -12) m.
mission:
  name: bench_two_lines
  frame: enu
  corners:
    - [0.0, 0.0]
    - [60.0, 0.0]
    - [60.0, 15.0]
    - [0.0, 15.0]
  line_spacing: 15.0
  point_spacing: 1.0
  speed: 1.1
  line_direction: longest_edge
  turn_style: auto
  lead_in: 10.0
  lead_out: 5.0
