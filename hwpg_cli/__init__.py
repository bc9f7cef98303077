"""hwpg: a humanoid walking pattern generator for the command line.

A re-implementation of jrl-walkgen's offline pattern generator (Stasse et al.,
design patterns for a humanoid walking pattern generator on HRP-2).
"""

__version__ = "0.1.0"
