"""Morvarid reports of bags: cross-track statistics, plots, bathymetric products."""
