"""Morvarid live graph for Foxglove / Lichtblick (read-only, loopback)."""
