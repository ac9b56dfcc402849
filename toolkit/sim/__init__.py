"""Simulation in MuJoCo: scenes, open- and closed-loop rollouts of plans, and their reports."""
