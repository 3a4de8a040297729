# Issue 12's sweep, current along the lines (simulated): the pure closed loop (the real
# hull simulator, the EKF from simulated GNSS/compass/IMU, guidance and mixer; no DDS)
# on two 60 m W-E lines 20 m apart at 1.1 m/s (the paper's three 150 m lines cost four
# times as much per point), the four laws, thruster misalignment 0 and 2 deg, 5 seeds
# per cell (sensor noise and GNSS-bias draws). The graph sample of the same conditions
# is bench/bench_guidance_graph.py.
#   .venv/bin/morvarid campaign bench/campaigns/current_sweep_along.yaml --out runs/current_sweep_along --workers 2
# Its table is in bench/README.md ("Holding lines in a current").
name: current_sweep_along
kind: sweep
seed: 12
sweep:
  mode: grid
  replicates: 5
  parameters:
    misalignment_deg: [0.0, 2.0]
    current_east: [0.1, 0.2, 0.3]   # m/s toward the East: along the W-E lines
    algorithm: [search_ball, los, ilos, alos]
  fixed:
    estimator: true       # the EKF in the loop, as the graph runs it
    mission: null         # planner.boustrophedon(lines, length, spacing)
    lines: 2
    length: 60.0
    spacing: 20.0
