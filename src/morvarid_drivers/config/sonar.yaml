# sonar_node defaults (morvarid_drivers.sonar.SonarConfig documents them): the boat's
# three echo sounders, one reader thread each, topics sonar/<name>/depth.
sonar:
  ros__parameters:
    names: [port, center, stbd]
    ports: [/dev/ttyUSB3, /dev/ttyUSB4, /dev/ttyUSB5]
    # published depth = depth below transducer + offset (m, DPT convention: + = the
    # transducer's depth below the waterline, so the result is depth below the surface).
    # 0.3 m is the transducer depth of the simulated hull; measure it on the boat.
    offsets: [0.3, 0.3, 0.3]
    frame_ids: [sonar_port_link, sonar_center_link, sonar_stbd_link]
    baud: 4800
    accept_missing_checksum: false
    max_line_length: 80
    stale_timeout: 2.0
    lost_timeout: 10.0
    depth_source: auto
    use_dpt_offset: false
    min_range: 0.3
    max_range: 200.0
    field_of_view: 0.14
    temperature_sigma: 0.2
