"""make synth's Yosys flow on a small core: it completes, finds no latch, maps the phi look-ups as
rtl/calprob.v's PHI_LOGIC says (the first 3 - PHI_LOGIC of a PE to block RAM, two per RAMB18, the
others to a table in logic with no memory cell) and reads the hierarchy's totals."""

from __future__ import annotations

import json
import math
import shutil

import pytest

from pymodel.core import spec
from pymodel.hw import regsgen, synth
from pymodel.hw.simenv import RTL

pytestmark = pytest.mark.skipif(shutil.which("yosys") is None, reason="yosys is installed by make setup")


# PHI_LOGIC's default in the core's header, which the run below synthesises
PHI_LOGIC = int({p.name: p.value for p in regsgen.top_interface(RTL / "kmem_core.v", "kmem_core")[0]}["PHI_LOGIC"])


@pytest.mark.parametrize("k_max", [3])
def test_core_synthesis(tmp_path, k_max):
    assert synth.main(["--top", "kmem_core", "--k", str(k_max), "--out-dir", str(tmp_path)]) == 0
    st = json.loads((tmp_path / f"kmem_core-exp5-k{k_max}" / "synth.json").read_text())
    cells = st["cells"]
    # 3 - PHI_LOGIC look-ups per PE in block RAM, two per dual-port ROM; the core has no other memory
    # large enough for a BRAM
    block, logic = (3 - PHI_LOGIC) * k_max, PHI_LOGIC * k_max
    assert cells.get("RAMB18E2", 0) == math.ceil(block / 2)
    assert cells.get("RAMB36E2", 0) == 0
    # the per-PE products stay in DSPs at any K (a multiplier lost to a typo would show here)
    assert st["DSP"] >= 10 * k_max
    assert st["LUT"] > 0 and st["FF"] > 0 and st["ltp"] > 0
    # the per-module split adds up to the totals, with one ROM per two look-ups
    mods = {r["module"]: r for r in st["modules"]}
    assert mods["phi_rom"]["instances"] == math.ceil(block / 2)
    # the table in logic: its address and output registers, and LUTs (the 512 x 16 table folds to about
    # 80 with MUXF7/8/9; 16 unfolded 512-to-1 multiplexers would be over 2,000), no RAM, no DSP
    lut_rom = mods["phi_rom_lut"]
    assert lut_rom["instances"] == logic
    pr = spec.preset("exp5")
    assert lut_rom["FF"] == (pr.lut_size - 1).bit_length() + pr.bw_phi and 0 < lut_rom["LUT"] < 300
    assert lut_rom["DSP"] == lut_rom["RAMB18"] == lut_rom["RAMB36"] == 0
    assert mods["calprob_pe"]["instances"] == k_max == mods["collect_stat_acc"]["instances"]
    for key in ("LUT", "FF", "DSP"):
        assert sum(r["instances"] * r[key] for r in st["modules"]) == st[key], key
    # a PE: three |d| products, phi0 phi1, phi01 phi2 and A Phi's high 26 bits (A's low 6 bits times
    # Phi are LUTs, A_DSP27); an accumulator set: r (z_x + z_y 2^17), r z_z and r z^2 per axis (PACK_RZ)
    assert mods["calprob_pe"]["DSP"] == 6 and mods["collect_stat_acc"]["DSP"] == 5


def test_lut_mul_moves_the_small_products_out_of_the_dsps(tmp_path):
    """--lut-mul 8: CollectStat's products (r * z_z, r * z^2: an 8-bit r; z^2 of an 8-bit z) leave the
    DSP48E2s for LUTs, all but the packed r * (z_x + z_y 2^17), whose narrower operand is r with a sign
    bit (9 bits), and nothing else changes but the LUT count."""
    runs = {}
    for w in (0, 8):
        assert synth.main(["--top", "collect_stat", "--k", "1", "--lut-mul", str(w), "--out-dir", str(tmp_path)]) == 0
        name = "collect_stat-exp5-k1" + (f"-lutmul{w}" if w else "")
        runs[w] = json.loads((tmp_path / name / "synth.json").read_text())
    # one component: r * z_x and r * z_y packed in one, r * z_z, r * z^2 per axis (5); z^2 per axis in
    # CollectStat (3); with W = 8 the packed product stays
    assert runs[0]["DSP"] == 8 and runs[8]["DSP"] == 1
    assert runs[8]["LUT"] > runs[0]["LUT"] and runs[8]["FF"] == runs[0]["FF"]
    assert runs[8]["lut_mul"] == 8


def test_stat_of_a_hierarchy_counts_instances():
    text = """
=== m ===
   Number of cells:                  3
     LUT2                            3

=== design hierarchy ===

   top                               1
     m                               4

   Number of cells:                 14
     LUT2                           12
     FDRE                            1
     INV                             1
"""
    st = synth.parse_stat(text)
    assert (st["LUT"], st["FF"]) == (13, 1)


def test_module_labels_name_parameterised_copies_by_module_and_parameters():
    """make synth's per-module table names a $paramod copy by its module and decoded parameters (it once
    printed "DATA_WIDTH=s32'00000000000000000000000010000000" as a module)."""
    assert synth.module_label("$paramod\\axis_pingpong\\DATA_WIDTH=s32'00000000000000000000000010000000") == \
        "axis_pingpong (DATA_WIDTH=128)"
    assert synth.module_label("$paramod\\rnd_shift\\SH=s8'11111100\\MODE=fast") == "rnd_shift (SH=-4, MODE=fast)"
    assert synth.module_label("$paramod$0123abcd\\calprob_pe") == "calprob_pe"
    assert synth.module_label("\\kmem_regs") == synth.module_name("\\kmem_regs") == "kmem_regs"
    copy = "$paramod\\axis_pingpong\\DATA_WIDTH=s32'00000000000000000000000001000000"
    st = (f"=== {copy} ===\n\n   Number of cells: 3\n     LUT2   1\n     FDRE   2\n\n"
          "=== top ===\n\n   Number of cells: 2\n     LUT3   1\n\n"
          f"=== design hierarchy ===\n\n   top   1\n     {copy}   2\n\n   Number of wires: 0\n")
    rows = {r["module"]: r for r in synth.parse_modules(st)}
    assert rows["axis_pingpong (DATA_WIDTH=64)"]["instances"] == 2
    assert rows["axis_pingpong (DATA_WIDTH=64)"]["FF"] == 2


def test_phi_logic_reaches_the_script_and_only_tops_with_calprob():
    """--phi-logic N sets CalProb's PHI_LOGIC through chparam (the RTL's default when not given) and is
    refused for a top without CalProb; the ECP5 placements' block-RAM override names only such tops."""
    from pymodel.hw import timing
    from pymodel.hw.simenv import RTL_MODULES

    assert "-set PHI_LOGIC 0 " in synth.script("exp5", 4, "kmem_core", phi_logic=0)
    assert "PHI_LOGIC" not in synth.script("exp5", 4, "kmem_core")
    with pytest.raises(SystemExit):
        synth.main(["--top", "collect_stat", "--k", "1", "--phi-logic", "1"])
    with pytest.raises(SystemExit):
        synth.main(["--top", "kmem_core", "--k", "1", "--phi-logic", "4"])
    assert all("calprob" in RTL_MODULES[top] for top in timing.ECP5_PHI_BLOCK)
