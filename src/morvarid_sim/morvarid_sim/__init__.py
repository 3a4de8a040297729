"""Simulated Morvarid hull speaking the boat's serial protocols through pseudo-terminals."""
