"""Morvarid launcher, profiles, parameters, the morvarid command line, recorder, player and report."""
