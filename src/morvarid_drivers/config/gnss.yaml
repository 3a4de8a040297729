# gnss_node defaults (morvarid_drivers.gnss.GnssConfig documents every parameter).
# The port is set per profile: boat_ports.yaml on the boat, $(run_dir)/dev/gnss in sim.
gnss:
  ros__parameters:
    port: /dev/ttyUSB0
    baud: 38400
    frame_id: gnss_link
    accept_missing_checksum: false
    max_line_length: 80
    stale_timeout: 1.0
    lost_timeout: 5.0
    # error model: horizontal sigma per axis = HDOP x UERE of the fix quality (m),
    # used when no recent GST gives the receiver's own statistics
    uere_gps: 1.5
    uere_dgps: 0.7
    uere_pps: 1.5
    uere_rtk_fixed: 0.03
    uere_rtk_float: 0.3
    uere_sbas: 0.8
    vertical_factor: 2.0
    gst_max_age: 1.5
    gll_fallback_after: 2.0
    velocity_sigma: 0.1
    velocity_source: auto
    time_source: auto
    max_time_backwards: 2
