"""ZMP reference strategies: footsteps → the ZMP the CoM generator tracks."""
