# mode_arbiter_node: command sources by priority manual > rc > gui > auto, failsafes.
# Times in s of the node clock. Actions: stop | hold | continue (battery low also return).
mode_arbiter:
  ros__parameters:
    rate: 20.0
    publish_on_command: true   # also publish at once on each command of the driving source (timer: news only)
    hull: morvarid
    manual_timeout: 0.5
    rc_timeout: 1.5            # ArduPilot Rover FS_TIMEOUT
    gui_timeout: 1.5           # the shore link lost while in gui
    auto_timeout: 0.4          # guidance dead -> zero thrust within 0.5 s (4 missed 10 Hz commands)
    manual_loss_action: continue
    rc_loss_action: continue   # RC goes quiet -> auto resumes
    gui_loss_action: hold
    no_source_action: stop
    no_source_timeout: 1.5
    auto_armed_at_start: true  # false: auto waits for the office's start (set so on the boat)
    gui_enabled_at_start: true
    ekf_timeout: 0.5
    ekf_max_pos_std: 3.0
    ekf_max_yaw_std: 0.35
    ekf_bad_time: 1.0          # ArduPilot FS_EKF: 1 s of bad EKF
    ekf_recover_time: 2.0
    ekf_action: stop
    gnss_dead_reckoning_time: 20.0
    gnss_action: stop
    battery_low_voltage: 47.6  # 14S Li-ion at 3.4 V/cell
    battery_low_fraction: 0.2
    battery_low_action: return
    battery_critical_voltage: 44.8
    battery_critical_fraction: 0.05
    battery_critical_action: stop
    battery_time: 5.0
    shallow_water_action: back_off  # bathy/shallow_water: back_off | stop | hold | continue
    back_off_distance: 15.0  # m back along the track, astern
    back_off_speed: 0.3  # m/s astern
    back_off_stopped: 0.05  # m/s: braking ends
    geofence_margin: 20.0  # m around the mission area (mission/plan); 0 = off
    geofence_action: hold  # outside the fence: hold | stop | continue
    hold:
      radius: 3.0
      max_speed: 1.0
      reverse_speed: 0.2
      approach_gain: 0.15
      heading_gain: 0.6
      max_yaw_rate: 0.3
      speed_gain: 0.5
      yaw_rate_gain: 1.5
      standoff: 1.5
      heading_deadzone: 0.5
      max_thrust: 150.0
      reverse_ratio: 0.5
