# A survey area of one's own for the long run (issue 23; memory by tools/rss_watch.py): a
# 600 m x 700 m ENU rectangle from the map origin, 25 m spacing, lines North-South
# along the longest edge (25 lines of 700 m, about 4.4 h at 1.1 m/s with the turns).
# The sim profile's boat starts at (-20, -12) m, beside the south-west corner.
mission:
  name: area_600x700
  frame: enu
  corners:
    - [0.0, 0.0]
    - [600.0, 0.0]
    - [600.0, 700.0]
    - [0.0, 700.0]
  line_spacing: 25.0
  point_spacing: 1.0
  speed: 1.1
  line_direction: longest_edge
  turn_style: auto
  lead_in: 10.0
  lead_out: 5.0
