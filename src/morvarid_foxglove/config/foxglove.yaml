# foxglove_node: the live graph for Foxglove / Lichtblick (read-only, loopback only).
# Started by `morvarid launch sim|boat --foxglove [PORT]`.
foxglove:
  ros__parameters:
    address: 127.0.0.1
    port: 8765
    scene_rate: 2.0
    track_spacing: 0.5
    max_track_points: 5000
    simulated: false           # the sim profile: true (every channel says "simulation")
