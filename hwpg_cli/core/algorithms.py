"""The algorithm table: each ``:SetAlgoForZmpTrajectory`` choice names the strategy of every stage."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Algorithm:
    """A ``:SetAlgoForZmpTrajectory`` choice: the strategies of each stage.

    Attributes:
        name: the script's name for it.
        help: one line for the docs.
        zmp_reference, com_generator, feet, posture: strategy names in their registries.
        second_stage: whether the multibody correction stage runs.
    """

    name: str
    help: str
    zmp_reference: str = "Kajita heuristic"
    com_generator: str = "Kajita preview control"
    feet: str = "polynomial feet"
    posture: str = "waist bound to the CoM"
    second_stage: bool = True


#: algorithm name → its strategies; strategy modules add theirs when imported
ALGORITHMS: dict[str, Algorithm] = {}


def register_algorithm(alg: Algorithm) -> Algorithm:
    ALGORITHMS[alg.name] = alg
    return alg


def algorithm_names() -> list[str]:
    """The algorithms, the default first, then alphabetically (independent of the import order)."""
    return sorted(ALGORITHMS, key=lambda n: (n != "Kajita", n.lower()))


register_algorithm(Algorithm("Kajita", "Kajita's heuristic ZMP, preview control, second (multibody) preview stage"))
register_algorithm(Algorithm("KajitaOneStage", "Kajita's heuristic ZMP and preview control, no second stage",
                             second_stage=False))
