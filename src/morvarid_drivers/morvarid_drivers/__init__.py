"""NMEA 0183 serial drivers for the Morvarid GNSS, compass, IMU and echo sounders."""
