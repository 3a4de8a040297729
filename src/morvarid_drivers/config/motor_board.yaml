# motor_board_node defaults (morvarid_drivers.board.MotorBoardConfig documents them;
# the protocol is docs/motor_board.md).
motor_board:
  ros__parameters:
    port: /dev/ttyUSB4
    baud: 115200
    calibration_port: ""    # '' = morvarid_common/config/thruster_default.yaml (a DEFAULT)
    calibration_stbd: ""
    reverse_port: false
    reverse_stbd: false
    min_thrust: 0.5
    rate: 20.0
    command_timeout: 0.5
    stale_timeout: 0.3
    lost_timeout: 1.0
    arm_on_connect: true
    rc_steer_channel: 1
    rc_throttle_channel: 3
    rc_enable_channel: 5
    rc_enable_us: 1700
    max_surge_ahead: 200.0
    max_surge_astern: 100.0
    max_yaw: 60.0
