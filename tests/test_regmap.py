"""The register map: one source (spec.json) for rtl/kmem_regs.vh, docs/registers.md and the PS driver."""

from __future__ import annotations

from pathlib import Path

import pytest

from pymodel.core import regmap

ROOT = Path(__file__).resolve().parent.parent


def test_committed_header_is_current():
    assert (ROOT / "rtl" / "kmem_regs.vh").read_text() == regmap.verilog_header(), \
        "rtl/kmem_regs.vh is stale: game spec --regs-vh > rtl/kmem_regs.vh"


def test_docs_table_is_current():
    assert regmap.markdown() in (ROOT / "docs" / "registers.md").read_text(), \
        "docs/registers.md is stale: paste `game spec --regs-md`"


def test_map_is_consistent():
    regs = regmap.registers()
    offs = [r.offset for r in regs]
    assert len(set(offs)) == len(offs) and all(o % 4 == 0 for o in offs)
    # everything the RTL and the driver name exists
    for name in ("ID", "VERSION", "CONFIG0", "CONFIG1", "CTRL", "STATUS", "N", "K", "G_SHIFT", "PTS_LO", "PTS_HI",
                 "PAR_LO", "PAR_HI", "STAT_LO", "STAT_HI", "CYCLES", "DROPPED"):
        regmap.register(name)
    assert regmap.bit("CTRL", "START") == 1
    assert regmap.get("CONFIG0", "K_MAX", 128 | (20 << 9)) == 128
    assert regmap.get("CONFIG0", "LOG2_N_MAX", 128 | (20 << 9)) == 20
    assert bin(regmap.field("G_SHIFT", "G_SHIFT").mask).count("1") >= 6  # G_SHIFT 0..47


def test_overlapping_fields_are_rejected():
    bad = [regmap.Register("X", 0, "rw", "", (regmap.Field("A", 0, 4, "rw", ""), regmap.Field("B", 3, 2, "rw", "")))]
    with pytest.raises(ValueError, match="overlaps"):
        regmap._check(bad)
    with pytest.raises(KeyError):
        regmap.offset("NOPE")
