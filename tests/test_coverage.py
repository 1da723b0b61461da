"""make coverage's pieces: the coverage.dat reader and merge, the per-file summary, the uncovered
list, the lcov file; and one real Verilator run with coverage on (a module testbench)."""

from __future__ import annotations

import os
import subprocess
import sys

from pymodel.hw import coverage, simenv
from pymodel.paths import REPO, RTL


def _point(f, line, page, name, count, col=3):
    keys = {"f": f, "l": line, "n": col, "t": "x", "page": f"{page}/m", "o": name, "h": "m"}
    return "C '" + "".join(f"\x01{k}\x02{v}" for k, v in keys.items()) + f"' {count}\n"


def test_parse_merge_summary(tmp_path):
    f = str(RTL / "axis_register.v")
    a = tmp_path / "a.dat"
    b = tmp_path / "b.dat"
    a.write_text("# SystemC::Coverage-3\n" + _point(f, 10, "v_line", "block", 0) + _point(f, 11, "v_branch", "if", 2)
                 + _point(f, 20, "v_toggle", "x[0]:0->1", 0) + _point(f, 20, "v_toggle", "x[0]:1->0", 1)
                 + _point("/elsewhere/tb.v", 5, "v_line", "block", 0))
    b.write_text(_point(f, 10, "v_line", "block", 3) + _point(f, 21, "v_toggle", "y[63]:0->1", 0))
    pts = coverage.merge([a, b])
    assert pts[(f, 10, 3, "v_line", "block")] == 3  # summed over runs
    s = coverage.summarise(pts)
    assert list(s["files"]) == ["axis_register.v"]  # only rtl/ counts
    assert s["total"]["line"] == {"hit": 2, "points": 2, "percent": 100.0}
    assert s["total"]["toggle"] == {"hit": 1, "points": 3, "percent": 33.3}
    lines, toggles = coverage.uncovered(pts)
    assert lines == [] and toggles == {"axis_register.v": ["x", "y"]}
    coverage.write_info(pts, tmp_path / "c.info")
    info = (tmp_path / "c.info").read_text()
    assert "DA:10,3" in info and "DA:11,2" in info and "LH:2" in info


def test_why():
    assert coverage.why('$error("bad DATA_WIDTH");').startswith("parameter check")
    assert coverage.why("count <= count + 1;") == "not reached by make test"


def test_a_verilator_run_writes_coverage(tmp_path):
    """A module testbench with $GAME_COVERAGE_DIR set leaves a coverage.dat that the reader counts."""
    env = simenv.sim_env({**os.environ, simenv.COVERAGE_ENV: str(tmp_path), "GAME_BUILD_TAG": "covtest-"})
    r = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "tb/axis_register",
                        "-k", "verilator"], cwd=REPO, env=env, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout[-2000:]
    dats = list(tmp_path.glob("axis_register-*.dat"))
    assert dats
    s = coverage.summarise(coverage.merge(dats))
    reg = s["files"]["axis_register.v"]
    assert reg["line"]["points"] > 10 and reg["line"]["percent"] > 80
    assert reg["toggle"]["points"] > 50 and reg["toggle"]["hit"] > 0


def test_functional_bins_are_sampled_and_merged(tmp_path):
    """tb/fcov.py in a process with $GAME_COVERAGE_DIR: a K-means pass with a tie at K = K_MAX, a
    status with an error bit, a stall; the merge counts those bins and lists the rest as never hit."""
    code = """
import numpy as np
import fcov
from pymodel.core import ip, spec
pr = spec.preset("exp5")
z = np.array([[0, 0, 0], [2, 0, 0], [1, 0, 0]])
fp = ip.FixedParams(mu=np.array([[0, 0, 0], [2, 0, 0]]), rstd=np.ones((2, 3), np.int64), w=np.ones(2, np.int64))
st = ip.run_pass(pr, z, fp, "km")
fcov.sample_pass(pr, z, fp, 1, 2, st, 0)
from pymodel.core import regmap
fcov.sample_status(regmap.bit("STATUS", "ERR_RD"))
fcov.sample_stall(["axil"])
"""
    env = {**os.environ, simenv.COVERAGE_ENV: str(tmp_path), "PYTHONPATH": str(REPO / "tb")}
    subprocess.run([sys.executable, "-c", code], cwd=REPO, env=env, check=True)
    fc = coverage.functional(sorted(tmp_path.glob("fcov-*.yml")))
    items = fc["items"]
    assert items["pass.k"]["k_max"] == 1 and items["pass.alg"]["km"] == 1 and items["pass.km_tie"]["True"] == 1
    assert items["status.bit"]["ERR_RD"] == 1 and items["stall.channel"]["axil"] == 1
    assert "pass.alg: em" in fc["never_hit"] and "status.bit: ERR_WR" in fc["never_hit"]
    assert 0 < fc["hit"] < fc["bins"]
