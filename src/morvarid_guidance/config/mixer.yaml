# Parameters of mixer_node (morvarid_guidance/mixer.py MixerConfig).
# Generated from the config dataclasses' defaults and descriptions.
mixer:
  ros__parameters:
    hull: "morvarid"  # hull model (thruster separation B)
    max_thrust: 150.0  # N, forward thrust limit per side
    reverse_limit: 75.0  # N, reverse thrust limit per side (magnitude)
    yaw_priority: true  # keep the yaw moment when saturated, give up surge
    min_thrust_fraction: 0.0  # deadband: |T| below this fraction of max_thrust -> 0 (the paper: 0.2)
    slew_rate: 300.0  # N/s per side, 0 = no limit
    watchdog_timeout: 0.5  # s without a command before zero thrust and ERROR
    rate: 20.0  # Hz, output rate (node)
    cmd_topic: "guidance/cmd_wrench"  # wrench command topic
    publish_on_command: true  # publish at once on each command, the timer only when the output changed or no command came since its previous tick (false: every timer tick only)
