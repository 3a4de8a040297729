"""Morvarid campaigns: sweeps of the simulated closed loop and batches over bags."""
