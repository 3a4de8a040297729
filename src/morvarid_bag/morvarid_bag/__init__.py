"""Morvarid bags: rosbag2 MCAP writer, reader, repair, replay time line; recorder and player nodes."""
