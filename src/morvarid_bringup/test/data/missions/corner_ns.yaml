# A non-paper area for test_bringup_sim_survey.py: 20 m (East) x 50 m (North) in
# the map's ENU frame, 20 m spacing: two North-South lines, at East 0 and East 20. The
# sim profile's boat starts at (-20, -12) m, beside the south-west corner; without its
# position the planner would start at the longest edge's first corner (East 20).
mission:
  name: corner_ns
  frame: enu
  corners:
    - [0.0, 0.0]
    - [20.0, 0.0]
    - [20.0, 50.0]
    - [0.0, 50.0]
  line_spacing: 20.0
  speed: 1.1
  lead_in: 10.0
  lead_out: 5.0
