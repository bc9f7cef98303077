"""``:arc x y α foot``: steps along a circular arc (jrl-walkgen's CreateArcInStepStack).

The arc has radius R = √(x² + y²) and turns α degrees; its centre lies at
distance R to the left of the walk (y > 0; to the right for y < 0, by mirror
symmetry). The arc length α·R along the middle radius is cut into steps of
0.15 m plus one shorter step; the feet sit on the radii R ± h (h: half the
feet spacing), the outer foot on the outer radius. ``foot`` is the side of the
first foot placed (−1 right, 1 left): it must be the foot that is not
supporting.
"""

from __future__ import annotations

import math

from hwpg_cli.language.tokens import Location
from hwpg_cli.steps.footsteps import RelativeStep

ARC_STEP = 0.15  # [m] arc length of one step on the middle radius


def arc_steps(x: float, y: float, alpha: float, foot: int, *, previous: list[RelativeStep], half_spacing: float,
              loc: Location) -> list[RelativeStep]:
    """Relative steps of an arc (see the module docstring).

    Args:
        x, y: the centre's offset [m]; only R and the side of y are used, as in jrl-walkgen.
        alpha: turning angle [deg], > 0.
        foot: first foot placed (−1 right, 1 left).
        previous: the steps before (their last y tells which foot supports).
        half_spacing: half the distance between the feet [m].
    """
    R = math.hypot(x, y)
    if half_spacing >= R:
        raise loc.error(f":arc radius {R:g} m is not larger than half the feet spacing {half_spacing:g} m "
                        "(expected a centre farther away; to turn on the spot, use :stepseq steps with a yaw, "
                        f"e.g. :stepseq 0.0 {2 * half_spacing:g} 20.0)")
    # alpha > 0 and foot = ±1: the command's schema checked them
    support = -1 if previous[-1].y < 0 else 1
    if foot != -support:
        raise loc.error(f":arc foot {foot}: the {'left' if foot == 1 else 'right'} foot is supporting "
                        f"(expected {-support}, the free foot, to be placed first)")
    mirror = -1.0 if y < 0 else 1.0
    s = foot * mirror  # work on the left-turning arc, mirror back at the end
    a = math.radians(alpha)
    n = int(math.floor(a * R / ARC_STEP + 1e-12))
    turns = [ARC_STEP / R] * n
    rest = a - n * ARC_STEP / R
    if rest * R > 1e-9:
        turns.append(rest)
    out = []
    heading = 0.0
    for d in turns:
        prev, heading = heading, heading + d
        r1 = R - s * half_spacing  # landing foot: outer radius for the right foot on a left turn
        r0 = R + s * half_spacing  # supporting foot
        # feet on circles around the centre (0, R); displacement in the new heading's frame
        lx = r1 * math.sin(heading) - r0 * math.sin(prev)
        ly = -(r1 * math.cos(heading) - r0 * math.cos(prev))
        c, sn = math.cos(heading), math.sin(heading)
        out.append(RelativeStep(c * lx + sn * ly, mirror * (-sn * lx + c * ly), mirror * math.degrees(d), loc))
        s = -s
    return out
