"""``hwpg plot``: the figures of a trajectory file (matplotlib, headless by default).

:mod:`~hwpg_cli.plot.data` reads the file; :mod:`~hwpg_cli.plot.figures` holds the
registry of figures, drawn by :mod:`~hwpg_cli.plot.timeseries`,
:mod:`~hwpg_cli.plot.topview`, :mod:`~hwpg_cli.plot.joints` and
:mod:`~hwpg_cli.plot.simulation` in the look of :mod:`~hwpg_cli.plot.style`.
Nothing here is imported by ``hwpg plan``; matplotlib is imported only when
figures are drawn.
"""
