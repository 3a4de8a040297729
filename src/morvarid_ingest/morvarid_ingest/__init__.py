"""Field recordings in: raw NMEA 0183 logs and other boats' bags (no rclpy)."""
