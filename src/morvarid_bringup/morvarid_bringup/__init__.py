"""Morvarid launcher, profiles, parameters, the morvarid command line and demo."""
