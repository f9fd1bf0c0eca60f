"""Baselines to compare against: the classical cascaded autopilot."""
