name: replay
description: replay a recorded bag - the player (recorded sensors, thruster commands, plan, truth, with clock), the EKF and guidance run again, recorded
use_sim_time: true
arguments: [bag]
nodes:
  player:
    package: morvarid_bringup
    executable: player_node
    set:
      bag: $(arg bag)
      use_sim_time: false   # the player is the clock
      # the recorded sensors and raw sentences, the recorded thruster commands (the EKF's
      # control input), the plan, and the simulator's truth when the bag has it
      topics: "gnss/fix,gnss/vel,gnss/time_reference,compass/heading,imu/data,sonar/port/depth,sonar/center/depth,sonar/stbd/depth,sonar/water_temperature,battery,gnss/nmea,compass/nmea,imu/raw,sonar/nmea,thrusters/port/thrust,thrusters/stbd/thrust,mission/path,mission/plan,sim/ground_truth"
      wait_for_subscribers: "gnss/fix,compass/heading,imu/data,thrusters/port/thrust,clock"
    on_exit: shutdown
  ekf:
    package: morvarid_ekf
    executable: ekf_node
    parameters: [morvarid_ekf/config/ekf.yaml]
  guidance:
    # runs again on the re-estimated state; its commands drive nothing (no mixer), they
    # are recorded beside the original ones for comparison
    package: morvarid_guidance
    executable: guidance_node
    parameters: [morvarid_guidance/config/guidance.yaml]
  recorder:
    package: morvarid_bringup
    executable: recorder_node
    set: {output: $(run_dir)/bag, custom_data: "morvarid.replay_of=$(arg bag)"}
options:
  rate:
    set: [player.rate]
    type: float
    help: playback speed (sim time per wall second, default 1)
  reparse:
    set: [player.reparse]
    choices: ["true", "false"]
    help: re-parse the recorded raw sentences through the drivers' parsers
  guidance:
    set: [guidance.algorithm]
    choices: [search_ball, los, ilos, alos]
    help: guidance law of the re-run
