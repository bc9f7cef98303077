"""``hwpg simulate``: replay a whole-body plan in pybullet and judge its balance.

Modules: :mod:`~hwpg_cli.simulate.plan_input` (what is read from the file),
:mod:`~hwpg_cli.simulate.urdf` (a URDF pybullet loads well),
:mod:`~hwpg_cli.simulate.world` (the pybullet world and its measurements),
:mod:`~hwpg_cli.simulate.replay` (the control loop),
:mod:`~hwpg_cli.simulate.verdict` (fall thresholds and metrics),
:mod:`~hwpg_cli.simulate.result_file` (the ``/simulation`` group),
:mod:`~hwpg_cli.simulate.frames`, :mod:`~hwpg_cli.simulate.progress`,
:mod:`~hwpg_cli.simulate.report`, :mod:`~hwpg_cli.simulate.run` (the command's steps).

Nothing here is imported by ``hwpg plan``; pybullet is imported only when a
replay starts.
"""
