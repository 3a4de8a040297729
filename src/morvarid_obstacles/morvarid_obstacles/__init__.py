"""morvarid_obstacles: lidar scans and ultrasonic ranges into tracked obstacles in map."""
