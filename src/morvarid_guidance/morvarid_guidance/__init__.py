"""Survey planner, search-ball and LOS guidance laws and the differential-thrust mixer.

Pure modules (numpy, no rclpy): ``mission`` (mission file, checks, geodetic <-> ENU),
``planner`` (lawnmower plan, plan JSON, GeoJSON), ``path`` (the tracked polyline),
``laws`` (search ball eq 10-14, LOS, ILOS, ALOS, heading and speed control),
``guidance`` (state machine), ``mixer`` (eq 4 inversion, saturation, watchdog),
``line_stats`` (Table 3 statistics), ``closed_loop`` (simulated closed loop with the
hull simulator). ROS adapters: ``planner_node``, ``guidance_node``, ``mixer_node``.
"""
