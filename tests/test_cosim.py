"""The co-simulation's small slice (make regression has the full matrix): whole frames of
Algorithm 3 on kmem_top under both simulators, bit-exact to the model at every pass, so the map
equals pymodel.core.fixed.fit's exactly; the checker reports a corrupted pass; the frame-rate model."""

from __future__ import annotations

import json

import numpy as np
import pytest

from pymodel import cli
from pymodel.apps import scenes
from pymodel.core import fixed, spec
from pymodel.hw import cosim


@pytest.fixture(scope="module")
def room_small():
    return scenes.room(1500, seed=5)


@pytest.mark.parametrize("sim,preset,k", [("icarus", "exp5", 4), ("verilator", "exp2", 8)])
def test_frame_on_rtl_equals_the_model(room_small, sim, preset, k):
    res = cosim.fit(room_small, k, preset, 2, 3, sim=sim, k_max=k)
    want = fixed.fit(room_small, k, preset, 2, 3)
    assert res.hw["checked"] and res.hw["mismatches"] == 0
    assert res.algs == want.algs == ["km"] * 2 + ["em"] * 3
    # every pass equal integer for integer, so every PS step and the final map are identical
    assert res.loglik == want.loglik
    np.testing.assert_array_equal(res.params.mu, want.params.mu)
    np.testing.assert_array_equal(res.params.var, want.params.var)
    np.testing.assert_array_equal(res.params.pi, want.params.pi)
    n = res.hw["n"]
    assert all(c <= spec.pass_cycle_bound(n, k, k) for c in res.hw["cycles"])  # docs/registers.md
    assert all(c >= n for c in res.hw["cycles"])


def test_a_corrupted_pass_is_reported(room_small):
    with pytest.raises(RuntimeError, match=r"pass 1 \(km\).*component 3 tau\[2\]"):
        cosim.fit(room_small, 4, "exp5", 2, 1, sim="icarus", k_max=4, corrupt_pass=1)


def test_icarus_at_a_large_k_max_warns_before_it_runs(monkeypatch):
    """A K_MAX = 128 build on Icarus would run for hours: the user is told before the build starts
    (and not for Verilator, nor for the Icarus default, the next power of two above K)."""
    assert cosim.slow_sim_warning("verilator", 128) is None
    assert cosim.slow_sim_warning("icarus", cosim.default_k_max(32, "icarus")) is None
    assert "--sim verilator" in cosim.slow_sim_warning("icarus", 128)

    class Stop(Exception):
        pass

    def stop(*_a, **_k):
        raise Stop

    monkeypatch.setattr(cosim, "JobDir", stop)
    pts = np.zeros((10, 3))
    with pytest.warns(RuntimeWarning, match="K_MAX = 128 is impractically slow"), pytest.raises(Stop):
        cosim.fit(pts, 4, "exp5", 1, 1, sim="icarus", k_max=128)


def test_frame_time_model():
    f = cosim.frame_time([100_000] * 35, 90_000, clock_mhz=250.0, ps_us_per_pass=25.0, ps_ns_per_point=10.0)
    assert f["ip_ms"] == pytest.approx(14.0)
    assert f["ip_fps"] == pytest.approx(1000 / 14.0)
    assert f["ps_model_ms"] == pytest.approx(35 * 0.025 + 0.9)
    assert f["system_fps"] == pytest.approx(1000 / (14.0 + 0.875 + 0.9))


def test_cli_fit_rtl_writes_the_report(tmp_path, capsys):
    rep = tmp_path / "r.json"
    rc = cli.main(["fit", "--scene", "room", "--n", "800", "--k", "4", "--backend", "rtl", "--sim", "icarus",
                   "--km-iters", "1", "--em-iters", "1", "--report", str(rep), "--out", str(tmp_path / "m.gmm"),
                   "--quiet"])
    assert rc == 0
    r = json.loads(rep.read_text())
    assert r["backend"] == "rtl" and r["rtl"]["bit_exact"] == {"checked_passes": 2, "mismatches": 0}
    assert len(r["rtl"]["cycles_per_pass"]) == 2 and r["rtl"]["fps"]["ip_fps"] > 0
    assert (tmp_path / "m.gmm").exists()
