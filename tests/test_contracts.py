"""The written contracts of the datapath modules' headers, as simulation checks in the RTL (`ifndef
SYNTHESIS`, $fatal naming the rule): each case breaks one on purpose and the simulation must stop
with that message (docs/verification.md, "Contracts"). The module testbenches are the control: they
keep the contracts and pass with the checks compiled in."""

from __future__ import annotations

import pytest

from pymodel.core import spec
from pymodel.hw.simenv import rtl_sources, run_cocotb
from pymodel.paths import TB

CASES = [
    ("calprob", "param_write_mid_pass", "a parameter written while a point is in the pipeline"),
    ("calprob", "setting_change_after_write", "G_SHIFT or KM_SHIFT changed after the parameters were written"),
    ("kmem_core", "param_write_mid_pass", "a parameter written while a pass was in flight"),
    ("kmem_core", "setting_change_mid_pass", "a pass setting changed while the pass was in flight"),
]


@pytest.mark.parametrize("sim", ["icarus", "verilator"])
@pytest.mark.parametrize("top,case,message", CASES, ids=[f"{t}-{c}" for t, c, _ in CASES])
def test_contract_check_fires(sim, top, case, message, monkeypatch, capfd):
    monkeypatch.setenv("GAME_PRESET", "exp5")
    with pytest.raises((AssertionError, RuntimeError)):  # the cocotb case failed, or $fatal ended the simulator
        run_cocotb(sim=sim, toplevel=top, test_module="contract_cases", test_dir=TB / "contracts",
                   parameters=spec.rtl_parameters(top, "exp5", 2), sources=rtl_sources(top),
                   extra_env={"CONTRACT_CASE": case}, build_tag=f"{top}-{case}-")  # a build per case: -n safe
    out = capfd.readouterr()
    assert f"contract broken: {message}" in out.out + out.err
