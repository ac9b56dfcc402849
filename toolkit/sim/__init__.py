"""Simulation in MuJoCo: rollouts, plan tracking, torque replay, contacts, MjSpec scene edits."""
