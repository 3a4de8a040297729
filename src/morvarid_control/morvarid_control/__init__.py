"""Morvarid control modes (manual, RC, GUI, autonomous), failsafes and the TCP shore link."""
