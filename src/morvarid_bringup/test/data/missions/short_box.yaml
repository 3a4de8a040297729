# A short simulated test mission near the paper's Caspian start: two 40 m lines 15 m
# apart (the ENU rectangle (0,0) (40,0) (40,15) (0,15) about 36.856451 N 53.369 E).
mission:
  name: short_box
  frame: geodetic
  corners:
    - [36.856451, 53.369]
    - [36.856450999, 53.369448537]
    - [36.856586165, 53.369448538]
    - [36.856586166, 53.369]
  line_spacing: 15.0
  point_spacing: 1.0
  speed: 1.1
  line_direction: longest_edge
  turn_style: auto
  lead_in: 10.0
  lead_out: 5.0
