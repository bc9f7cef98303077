"""The core parameters: the commands :func:`hwpg_cli.parameters.walk_parameters` reads.

They are registered here, by the core, so that a script's timing, sampling
and algorithm parse (and :class:`~hwpg_cli.parameters.WalkParameters` builds)
whichever strategies are loaded. Each keeps the name of the strategy that reads
it first as its first handler (``hwpg commands`` lists it); strategies that
read it too declare so with ``REGISTRY.handles``.
"""

from __future__ import annotations

from hwpg_cli.core.algorithms import ALGORITHMS, algorithm_names
from hwpg_cli.language.registry import Arg, parameter

PATTERN_GENERATOR = "pattern generator"
STEP_STACK = "step stack"
PREVIEW_COM = "Kajita preview control"
POLYNOMIAL_FEET = "polynomial feet"
ARM_SWING = "arm swing"

parameter("samplingperiod", Arg("T", float, "s", positive=True, maximum=1.0), default=(0.005,),
          handler=PATTERN_GENERATOR, help="control period of the generated trajectories")
parameter("SetAlgoForZmpTrajectory", Arg("algorithm", str, choices=algorithm_names), default=("Kajita",),
          handler=PATTERN_GENERATOR,
          help=lambda: "ZMP/CoM generation: " + "; ".join(f"{n}: {ALGORITHMS[n].help}" for n in algorithm_names()))
parameter("SetZMPFrame", Arg("frame", str, choices=("world", "waist")), default=("world",), handler=PATTERN_GENERATOR,
          help="frame of the ZMP target a real-time client asks for; hwpg stores both (/zmp/reference, "
               "/zmp/target_waist)")
parameter("singlesupporttime", Arg("t", float, "s", positive=True, maximum=60.0), default=(0.78,), handler=STEP_STACK,
          help="duration of a single-support phase (one swing)")
parameter("doublesupporttime", Arg("t", float, "s", positive=True, maximum=60.0), default=(0.02,), handler=STEP_STACK,
          help="duration of a double-support phase (ZMP transfer between feet)")
parameter("previewcontroltime", Arg("t", float, "s", positive=True, maximum=100.0), default=(1.6,),
          handler=PREVIEW_COM, help="preview window of the preview controllers (a multiple of the sampling period)")
parameter("comheight", Arg("z", float, "m", minimum=0.0, maximum=10.0), default=(0.0,), handler=PREVIEW_COM,
          help="CoM height of the cart-table model; 0: the robot's reference-pose CoM height")
parameter("stepheight", Arg("h", float, "m", minimum=0.0, maximum=2.0), default=(0.07,), handler=POLYNOMIAL_FEET,
          help="apex height of the swing foot")
parameter("omega", Arg("angle", float, "deg", minimum=-60.0, maximum=60.0), default=(0.0,), handler=POLYNOMIAL_FEET,
          help="toe/heel pitch of the swing foot at lift-off (about the toe) and landing (about the heel)")
parameter("armparameters", Arg("gain", float, minimum=0.0, maximum=10.0), default=(0.5,), handler=ARM_SWING,
          help="arm-swing gain g: hand dx = -g * 0.0907/0.2 * (foot x ahead of the waist); 0 keeps the arms still")
