"""The replay loop's joint targets: the plan interpolated at every simulation step, in blocks.

Truth: numpy's ``interp`` of each joint column on the step times.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from hwpg_cli.simulate.replay import _Track


def test_targets_are_the_plan_interpolated_at_each_step_time():
    rng = np.random.default_rng(3)
    n, T, dt = 40, 0.005, 0.002
    time = 1.0 + T * np.arange(n)
    q = rng.normal(size=(n, 7 + 5))
    v = rng.normal(size=(n, 6 + 5))
    track = _Track(SimpleNamespace(time=time, q=q, v=v, n=n), np.array([0, 2, 4]), dt)
    assert track.n_steps == round((time[-1] - time[0]) / dt)
    steps = np.arange(1, track.n_steps + 1)
    qt, vt = [], []
    for first in range(1, track.n_steps + 1, 7):  # blocks of any size give the same targets
        a, b = track.targets(first, min(first + 7, track.n_steps + 1))
        qt += a
        vt += b
    ts = time[0] + steps * dt
    for col, joint in enumerate([0, 2, 4]):
        assert np.allclose(np.array(qt)[:, col], np.interp(ts, time, q[:, 7 + joint]), atol=1e-12)
        assert np.allclose(np.array(vt)[:, col], np.interp(ts, time, v[:, 6 + joint]), atol=1e-12)
    # each sample is measured on the step closest to its time
    assert np.array_equal(track.record_step, np.rint((time - time[0]) / dt).astype(int))
