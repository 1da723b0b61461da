"""tb/mutate.py's mutations still apply: a mutation whose original text has gone from its source (the
RTL moved on) tests nothing, and tb/mutate.py would only report it as STALE when someone runs it."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("tb_mutate", ROOT / "tb" / "mutate.py")
mutate = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(mutate)


@pytest.mark.parametrize("mutation", mutate.MUTATIONS, ids=lambda m: m[0])
def test_every_testbench_mutation_still_applies(mutation):
    _what, source, original, mutated, selection = mutation
    text = (ROOT / source).read_text()
    assert text.count(original) == 1, f"{source}: the mutation's original text is not in the file exactly once"
    assert mutated != original
    assert (ROOT / selection[0].split("::")[0]).exists(), selection
