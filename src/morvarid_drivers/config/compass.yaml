# compass_node defaults (morvarid_drivers.compass.CompassConfig documents them).
compass:
  ros__parameters:
    port: /dev/ttyUSB1
    baud: 4800
    frame_id: compass_link
    accept_missing_checksum: false
    max_line_length: 80
    stale_timeout: 0.5
    lost_timeout: 3.0
    heading_source: auto
    # magnetic declination of the survey site (deg, East positive; set it from a
    # current world magnetic model): used for HDM and for HDG without a variation field
    declination_deg: 0.0
    deviation_deg: 0.0
    heading_sigma_deg: 1.0
    magnetic_sigma_deg: 2.0
    rot_sigma_deg_s: 0.5
    rot_max_age: 0.5
