"""Click parameter types shared by the subcommands: numbers that must be finite."""

from __future__ import annotations

import math

import click


class FiniteFloat(click.ParamType):
    """A float option that refuses ``nan``, ``inf`` and non-ASCII digits (exit 2, one line)."""

    name = "number"

    def convert(self, value: object, param: click.Parameter | None, ctx: click.Context | None) -> float:
        if isinstance(value, float):
            result = value
        else:
            from hwpg_cli.language.tokens import read_number

            number = read_number(str(value).strip())
            if number is None:
                self.fail(f"{value!r} is not a number (expected a decimal number such as 0.5 or 1e-3)", param, ctx)
            result = float(number)
        if not math.isfinite(result):
            self.fail(f"{value!r} is not finite (expected a finite number)", param, ctx)
        return result


FINITE = FiniteFloat()
