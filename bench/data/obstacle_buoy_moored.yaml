# SIMULATED obstacles for bench/data/obstacle_survey.yaml (issue 17): a buoy on the
# middle of line 1, a moored boat beside the turn from line 1 to line 2 (the arc's
# apex is at x = 100 m; the boat's edge 4.5 m beyond it).
obstacles:
  - {circle: [40.0, 0.0, 0.5], name: buoy, kind: buoy}
  - {circle: [107.0, 10.0, 2.5], name: moored boat, kind: vessel}
