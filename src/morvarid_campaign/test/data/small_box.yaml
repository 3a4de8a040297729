# A small simulated test mission near the paper's Caspian start: the ENU rectangle
# (0,0) (20,0) (20,8) (0,8) about 36.856451 N 53.369 E, two 20 m lines 8 m apart.
mission:
  name: small_box
  frame: geodetic
  corners:
    - [36.856451, 53.369]
    - [36.856451, 53.369224268]
    - [36.856523089, 53.369224268]
    - [36.856523089, 53.369]
  line_spacing: 8.0
  point_spacing: 1.0
  speed: 1.1
  line_direction: longest_edge
  turn_style: auto
  lead_in: 5.0
  lead_out: 3.0
