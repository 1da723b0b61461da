"""axis_register (skid buffer): the two-word buffers' tests (tb/two_word_buffer.py, shared with
axis_pingpong) on this toplevel, both simulators."""

from __future__ import annotations

from pathlib import Path

import pytest
from common import run_module
from two_word_buffer import (  # noqa: F401 (cocotb runs the tests it finds among this module's names)
    CASES,
    run_test_data,
    run_test_reset_mid_stream,
    run_test_stall_holds_two_words,
    run_test_throughput,
)

HERE = Path(__file__).resolve().parent


@pytest.mark.parametrize("parameters", CASES, ids=lambda p: f"w{p['DATA_WIDTH']}")
@pytest.mark.parametrize("sim", ["icarus", "verilator"])
def test_axis_register(sim, parameters):
    run_module(sim, "axis_register", HERE, parameters=parameters)
