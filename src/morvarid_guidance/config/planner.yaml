# Parameters of planner_node (morvarid_guidance/planner_node.py).
# Generated from the config dataclasses' defaults and descriptions.
planner:
  ros__parameters:
    mission_file: "caspian_field.yaml"  # mission YAML at start: a path or a name in config/missions/
    datum_lat: 36.856451  # deg, map origin latitude (shared with the EKF)
    datum_lon: 53.369  # deg, map origin longitude
    datum_alt: 0.0  # m, map origin ellipsoidal altitude
    frame_id: "map"  # frame of mission/path
    max_lines: 200  # refuse missions with more survey lines
    max_points: 200000  # refuse missions with more path points
    max_extent: 20000.0  # m, refuse corners farther from the datum
    min_edge: 0.5  # m, shorter edges make a degenerate quadrilateral
    turning_diameter: 10.0  # m, boat turning diameter: closer lines get bulb turns
    use_boat_position: true  # start at the path end nearest the boat (odometry)
    boat_wait_s: 30.0  # s a mission waits for the first boat position (then planned, re-ordered once)
    geojson_file: ""  # write each accepted plan as GeoJSON here ('' = off)
