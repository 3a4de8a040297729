"""Morvarid system identification: the hull of eq 5 from recorded bags (pure, no rclpy)."""
