"""Morvarid operator console: the office side of the shore link, served as a web page."""
