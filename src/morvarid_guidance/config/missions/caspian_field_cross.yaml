# The paper's field mission (Caspian Sea, Mazandaran) with two tie lines (issue 14):
# start at 36.856451 N 53.369000 E, three 150 m lines 25 m apart, West->East then back,
# 1.1 m/s, 1 m between path points.
# The corners are the ENU rectangle (0, 0) (150, 0) (150, 50) (0, 50) m about that start
# (converted with pymap3d.enu2geodetic), so the first line starts on the start point
# and the three lines lie on the two long edges and the middle of the area.
mission:
  name: caspian_field_cross
  frame: geodetic
  corners:
    - [36.856451000, 53.369000000]
    - [36.856450988, 53.370682016]
    - [36.856901540, 53.370682025]
    - [36.856901552, 53.369000000]
  line_spacing: 25.0
  point_spacing: 1.0
  speed: 1.1
  line_direction: longest_edge
  turn_style: auto
  lead_in: 10.0
  lead_out: 5.0
  # two tie lines North-South across the main lines (at 50 m and 100 m East), run after
  # them: morvarid bathy compares main and cross lines at the crossings
  cross_lines: 2
