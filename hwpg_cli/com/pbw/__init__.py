"""Wieber's QP (PBW, Stasse et al. §6.3): the CoM whose ZMP stays inside the support polygons.

``commands`` :setpbwconstraint and :setpbwparameters, ``strategy`` the CoM generator, ``constraints``
the polygons per sample, ``formulation`` the matrices of eqs. 15–20, ``walk`` the problem and the solver
statistics, ``backends`` the registry of solvers: the receding horizon (``receding_tables``,
``receding_daqp``, and ``horizon_qp`` for the generic ones) and the whole walk (``whole``, on the B-spline
form of ``bspline_qp`` solved by ``active_set``) (``docs/pbw.md``).
"""
