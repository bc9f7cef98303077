"""Planners that rewrite the steps, the feet and the upper body of a walk (paper section 6).

- :mod:`~hwpg_cli.planners.obstacle`: the obstacle of ``:obstacleparameters`` and
  the step-over commands.
- :mod:`~hwpg_cli.planners.collision`: distances between the robot's collision
  geometry and the obstacle (pinocchio + coal).
- :mod:`~hwpg_cli.planners.step_over`: the planner of walk mode 2, which searches
  the step length and the CoM height that step over the obstacle.

The swing splines over the obstacle are a foot strategy
(:mod:`hwpg_cli.feet.step_over`), the waist yaw and torso counter-rotation a
posture strategy (:mod:`hwpg_cli.posture.step_over`); the planner names both.
"""
