"""Physical constants shared by every stage (one value, so that the stages and the file agree)."""

#: standard gravity [m/s²], as jrl-walkgen's controllers use it
GRAVITY = 9.81
