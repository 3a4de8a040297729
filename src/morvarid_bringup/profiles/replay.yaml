name: replay
description: replay a recorded bag - the player (recorded sensors, thruster commands, plan, truth, with clock), the EKF and guidance run again, recorded
use_sim_time: true
arguments: [bag]
nodes:
  player:
    package: morvarid_bag
    executable: player_node
    set:
      bag: $(arg bag)
      use_sim_time: false   # the player is the clock
      # the recorded sensors (what the EKF and the survey use), the recorded thruster
      # commands (the EKF's control input), the plan, and the simulator's truth when the
      # bag has it. The raw sentence topics are played only with --reparse (they add
      # most of the messages and nothing here reads them otherwise).
      topics: "gnss/fix,gnss/vel,gnss/time_reference,compass/heading,imu/data,sonar/port/depth,sonar/center/depth,sonar/stbd/depth,sonar/water_temperature,battery,thrusters/port/thrust,thrusters/stbd/thrust,mission/path,mission/plan,sim/ground_truth"
      # the EKF's own subscriptions (the recorder subscribes to everything at once)
      wait_for_subscribers: "gnss/fix@ekf,gnss/vel@ekf,compass/heading@ekf,imu/data@ekf,thrusters/port/thrust@ekf,thrusters/stbd/thrust@ekf,clock@ekf,clock@recorder"
      # header stamps, not log times (a loaded recorder logs seconds late), from where
      # the live EKF started, and never more than max_lead ahead of the EKF's estimate
      timing: header
      start_at_estimate: true
      pace_topic: odometry/filtered
      max_lead: 0.3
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
    package: morvarid_bag
    executable: recorder_node
    set: {output: $(run_dir)/bag, custom_data: "morvarid.replay_of=$(arg bag)"}
    on_exit: restart          # not critical: a restarted recorder adds a split to the bag
    max_restarts: 5
    restart_delay: 0.1
options:
  rate:
    set: [player.rate]
    type: float
    help: playback speed (sim time per wall second, default 1; a maximum, the player waits for the EKF)
  reparse:
    set: [player.reparse]
    choices: ["true", "false"]
    help: re-parse the recorded raw sentences through the drivers' parsers
  guidance:
    set: [guidance.algorithm]
    choices: [search_ball, los, ilos, alos]
    help: guidance law of the re-run
  start:
    set: [player.start]
    type: float
    help: s after the bag's first message to start at (default 0; the live EKF's start is used when later)
  play_duration:
    set: [player.duration]
    type: float
    help: s of the bag to play from the start (default 0 = to the end)
  timing:
    set: [player.timing]
    choices: [header, received, log]
    help: play at header stamps (default), at the log times kept within 0.9 s of the stamps, or at the log times
