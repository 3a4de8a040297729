# shore_link_node: the office TCP link (protocol morvarid.shore/1, see the package README).
# The shared secret comes from secret_file, else the MORVARID_SHORE_SECRET environment
# variable, else (generate_secret) a random one written to info_file; with none, every
# command is refused. Read-only observers need no secret and get telemetry only.
shore_link:
  ros__parameters:
    address: 127.0.0.1         # 0.0.0.0 to listen on the radio link
    port: 7788
    secret_file: ""
    generate_secret: false     # the sim profile: true (a secret of the run's own)
    info_file: ""              # the sim profile: $(run_dir)/shore.json
    max_observers: 4           # read-only observers (telemetry, no commands); 0 = none
    telemetry_without_auth: false
    telemetry_rate: 10.0
    max_clients: 16
    max_pending: 8
    max_line_bytes: 16384
    max_output_bytes: 262144
    telemetry_skip_bytes: 65536
    message_rate: 20.0
    message_burst: 40.0
    auth_timeout: 10.0
    max_inbound: 256
    stale_after: 2.0
    request_timeout: 3.0
    mission_timeout: 10.0
    gui_max_thrust: 400.0
    gui_max_surge: 800.0
    gui_max_yaw: 500.0
    max_path_points: 2000
    max_rss_mb: 400.0
    simulated: false           # the sim profile: true (telemetry says "simulated": true)
