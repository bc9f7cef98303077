"""Foot trajectory strategies: footsteps → sole poses over time."""
