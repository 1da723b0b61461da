"""game.core (FuseSoC CAPI2): current with the project's file lists, and its targets work: the
Verilator lint target passes, an exported sim target says it needs --no-export. The sim targets'
testbenches are the module testbenches that tb/ runs anyway (one is run through FuseSoC here)."""

from __future__ import annotations

import shutil
import subprocess

import pytest

from pymodel.hw import coregen, simenv
from pymodel.paths import REPO, RTL

FUSESOC = shutil.which("fusesoc", path=str(REPO / ".venv" / "bin")) or shutil.which("fusesoc")
pytestmark = pytest.mark.skipif(FUSESOC is None, reason="fusesoc not installed (make setup)")


def fusesoc(*args, tmp_path, no_export=False):
    cmd = [FUSESOC, "--cores-root", str(REPO), "run", *(["--no-export"] if no_export else []), "--build-root",
           str(tmp_path / "build"), *args, coregen.NAME.rsplit(":", 1)[0]]
    # its own build folder: the module's testbench may be running beside it under pytest -n
    env = {**simenv.sim_env(), "GAME_BUILD_TAG": "fusesoc-"}
    return subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True)


def test_core_is_current():
    assert not coregen.stale(), "game.core is stale: game spec --core > game.core"


def test_core_lists_every_rtl_file():
    text = coregen.CORE.read_text()
    for v in RTL.glob("*.v"):
        assert f"- rtl/{v.name}" in text, v.name
    for m in coregen._tb_modules():
        assert f"sim_{m}:" in text


def test_lint_target_passes(tmp_path):
    r = fusesoc("--target", "lint", tmp_path=tmp_path)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]


def test_lint_target_fails_on_a_lint_error(tmp_path):
    """The same target on a core whose RTL has a -Wall warning fails (a lint that cannot fail proves nothing)."""
    root = tmp_path / "core"
    shutil.copytree(RTL, root / "rtl")
    shutil.copy(coregen.CORE, root / "game.core")
    v = root / "rtl" / "kmem_regs.v"
    v.write_text(v.read_text().replace("\nendmodule", "\nwire lint_probe_dangling;\nendmodule", 1))
    cmd = [FUSESOC, "--cores-root", str(root), "run", "--build-root", str(tmp_path / "build"), "--target", "lint",
           coregen.NAME.rsplit(":", 1)[0]]
    r = subprocess.run(cmd, cwd=tmp_path, env=simenv.sim_env(), capture_output=True, text=True)
    assert r.returncode != 0 and "lint_probe_dangling" in r.stdout + r.stderr


def test_sim_target_runs_the_testbench(tmp_path):
    r = fusesoc("--target", "sim_axis_register", tmp_path=tmp_path, no_export=True)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    assert "passed" in r.stdout and "failed" not in r.stdout.split("=")[-1]


def test_exported_sim_target_says_why_it_cannot_run(tmp_path):
    r = fusesoc("--target", "sim_axis_register", tmp_path=tmp_path)
    assert r.returncode != 0 and "--no-export" in r.stderr
