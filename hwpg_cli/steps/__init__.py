"""Step stack: the script's relative steps → absolute footsteps with their timing."""
