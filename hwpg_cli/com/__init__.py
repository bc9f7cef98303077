"""CoM generation: from a ZMP reference to a CoM trajectory (preview control, QPs, …)."""
