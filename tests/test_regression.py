"""make regression's bookkeeping (pymodel.hw.regression), on three small model-only cases: every
finished case is in the rows file at once, a run stopped early loses only its unfinished cases
(`--resume` runs just those, `--rescore` tabulates the rows file), and the table covers them all."""

from __future__ import annotations

import json

import pytest

from pymodel.hw import regression

CASES = [regression.Case(f"blobs-{i}", "blobs", 600, 3, "exp2", "model", seed=i, km_iters=2, em_iters=2)
         for i in range(3)]


@pytest.fixture
def small_matrix(monkeypatch):
    monkeypatch.setattr(regression, "cases", lambda quick=False: list(CASES))


def test_a_stopped_run_keeps_its_finished_cases_and_resume_runs_the_rest(small_matrix, tmp_path, capsys):
    regression.main(["--out-dir", str(tmp_path)])
    rows_file = tmp_path / regression.ROWS_FILE
    first = regression.load_rows(rows_file)
    assert sorted(r["name"] for r in first) == [c.name for c in CASES]
    table = json.loads((tmp_path / "regression.json").read_text())
    assert [r["name"] for r in table["rows"]] == [c.name for c in CASES]

    # a run killed after its first case, in the middle of writing its second
    keep = next(r for r in first if r["name"] == "blobs-1")
    rows_file.write_text(json.dumps(keep) + "\n" + '{"name": "blobs-0", "cut sh')
    capsys.readouterr()
    regression.main(["--out-dir", str(tmp_path), "--resume"])
    assert "1 case(s) kept" in capsys.readouterr().out
    after = regression.load_rows(rows_file)
    assert sorted(r["name"] for r in after) == [c.name for c in CASES]  # blobs-1 not run again
    assert next(r for r in after if r["name"] == "blobs-1")["wall_s"] == keep["wall_s"]
    table = json.loads((tmp_path / "regression.json").read_text())
    assert [r["name"] for r in table["rows"]] == [c.name for c in CASES]
    # the same measurements give the same row on a re-run of the deterministic model
    again = next(r for r in table["rows"] if r["name"] == "blobs-0")
    was = next(r for r in first if r["name"] == "blobs-0")
    assert again["loglik_rtl"] == was["loglik_rtl"] and again["verdict"] == was["verdict"]


def test_rescore_reads_a_rows_file(small_matrix, tmp_path):
    rows = tmp_path / "partial" / regression.ROWS_FILE
    regression.main(["--out-dir", str(rows.parent), "--only", "blobs-2"])
    out = tmp_path / "rescored"
    regression.main(["--out-dir", str(out), "--rescore", str(rows)])
    table = json.loads((out / "regression.json").read_text())
    assert [r["name"] for r in table["rows"]] == ["blobs-2"]
    assert table["summary"].startswith("1 cases:")


def test_resume_drops_rows_measured_on_other_sources(small_matrix, tmp_path, capsys):
    regression.main(["--out-dir", str(tmp_path), "--only", "blobs-0"])
    rows_file = tmp_path / regression.ROWS_FILE
    (row,) = regression.load_rows(rows_file)
    assert row["source_digest"] == regression.source_digest()
    row["source_digest"] = "another-rtl"
    rows_file.write_text(json.dumps(row) + "\n")
    capsys.readouterr()
    regression.main(["--out-dir", str(tmp_path), "--only", "blobs-0", "--resume"])
    assert "not kept" in capsys.readouterr().out
    (again,) = [r for r in regression.load_rows(rows_file) if r["source_digest"] != "another-rtl"]
    assert again["name"] == "blobs-0"


def test_the_split_keeps_builds_whole_and_balances_the_estimated_work():
    """The full matrix's build groups over two workers: every case once, no build group on both (they
    would share a build folder), and the heavier worker within 7/6 of the best split found by trying
    every assignment of the groups (the bound of costliest-first greedy for two workers)."""
    import itertools

    todo = regression.cases()
    parts = regression.split(todo)
    assert sorted(c.name for p in parts for c in p) == sorted(c.name for c in todo)
    groups = regression.build_groups(todo)
    for g in groups:
        assert sum(any(c in p for c in g) for p in parts) == 1
    heavier = max(sum(regression.group_cost(g) for g in groups if g[0] in p) for p in parts)
    costs = [regression.group_cost(g) for g in groups]
    best = min(max(sum(c for c, side in zip(costs, sides, strict=True) if side == s) for s in (0, 1))
               for sides in itertools.product((0, 1), repeat=len(groups)))
    assert heavier <= best * 7 / 6
    # the RTL's groups are not all on one worker (the thirteenth round's run put them there)
    assert all(any(c.sim != "model" for c in p) for p in parts)
