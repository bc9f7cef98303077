"""Wieber's QP (PBW, Stasse et al. §6.3): the CoM whose ZMP stays inside the support polygons.

``constraints`` the polygons per sample, ``formulation`` the matrices of eqs. 15–20, ``solvers``
the receding horizon and whole-walk backends, ``strategy`` the CoM generator and its commands
(``docs/pbw.md``).
"""
