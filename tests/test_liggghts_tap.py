"""Real LIGGGHTS tapping runs (small cases)."""

from __future__ import annotations

import numpy as np
import pytest

pytestmark = pytest.mark.liggghts


def test_ci_tap_compacts(run_preset):
    s = run_preset("ci-tap")
    phi = np.asarray(s["phi"])
    assert s["gamma"] == 3.0 and len(phi) == s["taps"] + 1
    assert phi[0] < 0.59  # loose start
    assert s["particles_kept"]
    # compaction: the last taps are denser than the start, beyond the tap-to-tap scatter
    scatter = np.std(np.diff(phi[len(phi) // 2:]))
    assert phi[-3:].mean() - phi[0] > max(0.01, 2 * scatter)
    # a tap ends when the column is at rest, not after a fixed long cycle
    assert all(t < 1.0 for t in s["tap_time_s"]) and not s["relax_timeouts"]


def test_strong_taps_keep_every_grain(run_preset):
    """Gamma = 15: solid -> gas -> solid every tap; the shrink-wrapped box keeps all grains.
    One of the preset's three taps (each tap is the same hard case; each adds ~10 s)."""
    s = run_preset("tap-strong", {"protocol.taps": 1})
    assert s["particles_kept"] and s["n_particles"] == 600
    assert len(s["phi"]) == 2
    assert all(0.5 < p < 0.7 for p in s["phi"])
