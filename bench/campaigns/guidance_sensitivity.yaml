# Sensitivity of the four guidance laws to a water current across the lines and to
# thruster misalignment (simulated): the pure closed loop (the real hull simulator,
# EKF from simulated GNSS/compass/IMU, guidance and mixer code; no DDS), two 60 m
# lines 20 m apart at 1.1 m/s, 2 seeds per cell (sensor noise and GNSS-bias draws).
# 4 laws x 4 currents x 4 misalignments x 2 seeds = 128 points, ~3 min on 2 free cores.
#   .venv/bin/morvarid campaign bench/campaigns/guidance_sensitivity.yaml --out runs/guidance_sensitivity --workers 2
# Its table is in bench/README.md ("Campaigns").
name: guidance_sensitivity
kind: sweep
seed: 19
sweep:
  mode: grid
  replicates: 2
  parameters:
    algorithm: [search_ball, los, ilos, alos]
    current_north: [0.0, 0.1, 0.2, 0.3]   # m/s toward the North: across the W-E lines
    misalignment_deg: [0.0, 1.0, 2.0, 3.0]
  fixed:
    estimator: true       # the EKF in the loop, as the graph runs it
    mission: null         # planner.boustrophedon(lines, length, spacing)
    lines: 2
    length: 60.0
    spacing: 20.0
plots:
  panel: algorithm
  x: misalignment_deg
  y: current_north
  metrics: [rmse_mean, rmse_max]
