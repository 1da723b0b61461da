"""make bench's split of the co-simulated frame's hardware time (pymodel/hw/bench.py): the share left
to Python after the simulator's own time, and the report's text when that share is below the noise.
The timings themselves are make bench's (never asserted here)."""

from __future__ import annotations

import pytest

from pymodel.hw.bench import python_share


def test_share_is_the_hardware_time_less_the_simulator_alone():
    # 1,000,000 cycles at 200K cycles/s with Python idle is 5 s of simulator in a 12 s hardware time
    share, text = python_share(12.0, 1_000_000, 200_000.0)
    assert share == pytest.approx(7.0)
    assert text == "Python PS during passes 7.0 s"


def test_a_negative_share_is_reported_as_not_resolved_with_both_rates():
    # the frame ran at 1,000,000 / 4 s = 250K cycles/s, faster than the idle run's 200K: 4 - 5 = -1 s
    share, text = python_share(4.0, 1_000_000, 200_000.0)
    assert share == pytest.approx(-1.0)
    assert "not resolved" in text and "-1.0 s" in text
    assert "200.0K cycles/s" in text and "the frame 250.0K" in text
