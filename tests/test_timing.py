"""make timing's two proxies on small designs: the logic-level count on hand-built netlists (expected
values counted by hand), the harness, and the real flows on the reference module and one PE: the
ECP5 place-and-route reports an fmax and a critical path inside the design, and the PE meets the
8-level budget of issue 12 in the UltraScale+ netlist."""

from __future__ import annotations

import json
import re
import shutil

import pytest

from pymodel.hw import timing


def _cell(t, conns, dirs, params=None, src=""):
    return {"type": t, "connections": conns, "port_directions": dirs, "parameters": params or {},
            "attributes": {"src": src} if src else {}}


def _lut(i, o, n=2):
    return _cell(f"LUT{n}", {"I0": i, "O": [o]}, {"I0": "input", "O": "output"})


def _ff(d, q, src="m.v:1"):
    return _cell("FDRE", {"C": [1], "D": [d], "Q": [q]}, {"C": "input", "D": "input", "Q": "output"}, src=src)


def _netlist(cells):
    return {"modules": {"top": {"cells": cells, "netnames": {}}}}


def test_levels_count_luts_carries_and_dsp_registers():
    # FF(q=10) -> LUT -> CARRY4 -> CARRY4 -> CARRY4 -> LUT -> FF: 1 + 3/2 + 1 = 3.5, reported as 4
    c4 = {"CI": "input", "DI": "input", "S": "input", "O": "output", "CO": "output"}
    cells = {
        "src": _ff(2, 10),
        "l1": _lut([10], 11),
        "c1": _cell("CARRY4", {"CI": [11], "DI": [], "S": [], "O": [], "CO": [12]}, c4),
        "c2": _cell("CARRY4", {"CI": [12], "DI": [], "S": [], "O": [], "CO": [13]}, c4),
        "c3": _cell("CARRY4", {"CI": [13], "DI": [], "S": [], "O": [], "CO": [14]}, c4),
        "l2": _lut([14], 15),
        "dst": _ff(15, 16, src="top.v:1|m.v:3"),
        # a DSP with its P register starts a path: LUT after it is one level
        "dsp": _cell("DSP48E2", {"A": [16], "B": [16], "P": [20], "CLK": [1]},
                     {"A": "input", "B": "input", "P": "output", "CLK": "input"}, {"AREG": 1, "BREG": 1, "PREG": 1}),
        "l3": _lut([20], 21),
        "dst2": _ff(21, 22),
    }
    res = timing.logic_levels(_netlist(cells), "top", {"u": "m"})
    m = res["modules"]["m"]
    assert m["levels"] == 4 and m["to"] == "dst"
    assert m["composition"] == {"CARRY4": 3, "LUT": 2}
    assert res["unknown_cell_types"] == []


def test_levels_through_an_unregistered_dsp():
    # FF -> LUT -> DSP (no registers) -> LUT -> FF: three levels
    cells = {
        "a": _ff(2, 10),
        "l1": _lut([10], 11),
        "dsp": _cell("DSP48E2", {"A": [11], "B": [11], "P": [12]}, {"A": "input", "B": "input", "P": "output"},
                     {"AREG": 0, "BREG": 0, "MREG": 0, "PREG": 0}),
        "l2": _lut([12], 13),
        "b": _ff(13, 14),
    }
    assert timing.logic_levels(_netlist(cells), "top", {"u": "m"})["modules"]["m"]["levels"] == 3


def _ebr(do_a):
    conns = {"CLKA": [1], "CLKB": [1], "CEA": [2], "OCEA": ["1"], "OCEB": ["1"]}
    dirs = {"CLKA": "input", "CLKB": "input", "CEA": "input", "OCEA": "input", "OCEB": "input"}
    for i in range(18):
        conns[f"DOA{i}"] = [do_a[i]] if i < len(do_a) else [100 + i]
        dirs[f"DOA{i}"] = "output"
    return _cell("DP16KD", conns, dirs, {"REGMODE_A": "NOREG", "REGMODE_B": "NOREG"})


def _tff(d, q, ce=3, clk=1, lsr="0"):
    return _cell("TRELLIS_FF", {"CLK": [clk], "CE": [ce], "LSR": [lsr], "DI": [d], "Q": [q]},
                 {"CLK": "input", "CE": "input", "LSR": "input", "DI": "input", "Q": "output"},
                 {"CEMUX": "CE", "CLKMUX": "CLK", "GSR": "DISABLED", "REGSET": "RESET"})


def _ecp5_netlist(cells):
    return {"modules": {"timing_harness": {"cells": cells, "netnames": {}, "ports": {}}}}


def test_ebr_output_register_packed_when_it_is_the_same_circuit():
    # two used read bits, each into one flip-flop with the RAM's clock and a shared enable: packed
    cells = {"ram": _ebr([10, 11]), "f0": _tff(10, 20), "f1": _tff(11, 21), "use": _lut([20], 30)}
    packed = timing.pack_ebr_outreg(_ecp5_netlist(cells))
    assert packed == [{"ram": "ram", "port": "A", "bits": 2}]
    assert "f0" not in cells and "f1" not in cells
    ram = cells["ram"]
    assert ram["parameters"]["REGMODE_A"] == "OUTREG" and ram["parameters"]["REGMODE_B"] == "NOREG"
    assert ram["connections"]["DOA0"] == [20] and ram["connections"]["DOA1"] == [21]
    assert ram["connections"]["OCEA"] == [3]


# flip-flops neither block-register packer may take: a reset, a clock of their own, a clock enable
# other than the block's (timing._ff_clock_enable, the one rule both packers share)
_FF_NOT_PACKABLE = {"reset": {"lsr": 5}, "other_clock": {"clk": 7}, "two_enables": {"ce": 4}}


@pytest.mark.parametrize("case", ["fanout", "reset", "other_clock", "two_enables", "logic_between"])
def test_ebr_output_register_left_alone(case):
    cells = {"ram": _ebr([10, 11]), "f0": _tff(10, 20), "f1": _tff(11, 21)}
    if case == "fanout":  # the read bit also feeds logic
        cells["use"] = _lut([10], 30)
    elif case in _FF_NOT_PACKABLE:
        cells["f1"] = _tff(11, 21, **_FF_NOT_PACKABLE[case])
    else:  # a LUT between the RAM and the flip-flop
        cells["l"] = _lut([11], 12)
        cells["f1"] = _tff(12, 21)
    before = json.dumps(cells, sort_keys=True)
    assert timing.pack_ebr_outreg(_ecp5_netlist(cells)) == []
    assert json.dumps(cells, sort_keys=True) == before


def _mult(a, b, p):
    """A MULT18X18D with operand bits a, b (a bit number, or "0" for a constant) and product bits p."""
    conns, dirs = {}, {}
    for op, bits in (("A", a), ("B", b)):
        for i in range(18):
            conns[f"{op}{i}"] = [bits[i]] if i < len(bits) else ["0"]
            dirs[f"{op}{i}"] = "input"
    for i in range(36):
        conns[f"P{i}"] = [p[i]] if i < len(p) else [300 + i]
        dirs[f"P{i}"] = "output"
    return _cell("MULT18X18D", conns, dirs, {})


def test_mult_input_registers_packed_when_it_is_the_same_circuit():
    # A from two flip-flops (one also feeds a LUT), B from one: both operands into the block's
    # input registers, each with its flip-flops' enable; the flip-flop with another load stays
    cells = {"m": _mult([20, 21], [22], [40, 41]), "fa0": _tff(10, 20), "fa1": _tff(11, 21),
             "fb0": _tff(12, 22, ce=4), "use": _lut([21], 30), "p0": _tff(40, 50), "p1": _tff(41, 51)}
    packed = timing.pack_mult_regs(_ecp5_netlist(cells), output=False)
    assert packed == [{"mult": "m", "A": 2, "B": 1}]
    m = cells["m"]
    assert m["connections"]["A0"] == [10] and m["connections"]["A1"] == [11] and m["connections"]["B0"] == [12]
    assert m["connections"]["A2"] == ["0"]  # constants untouched
    assert m["parameters"]["REG_INPUTA_CLK"] == "CLK0" and m["parameters"]["REG_INPUTB_CLK"] == "CLK0"
    assert m["connections"]["CLK0"] == [1] and m["connections"]["CE0"] == [3] and m["connections"]["CE1"] == [4]
    assert m["connections"]["RST0"] == ["0"] and m["port_directions"]["CLK0"] == "input"
    assert "fa0" not in cells and "fb0" not in cells and "fa1" in cells  # fa1 still drives the LUT
    assert "p0" in cells and "REG_OUTPUT_CLK" not in m["parameters"]  # output=False: product left
    # with the output register too: the product's flip-flops go into the block
    cells = {"m": _mult([20], [22], [40, 41]), "fa0": _tff(10, 20), "fb0": _tff(12, 22),
             "p0": _tff(40, 50), "p1": _tff(41, 51)}
    assert timing.pack_mult_regs(_ecp5_netlist(cells)) == [{"mult": "m", "A": 1, "B": 1, "P": 2}]
    assert cells["m"]["connections"]["P0"] == [50] and cells["m"]["connections"]["P1"] == [51]
    assert set(cells) == {"m"}
    # a product register that is the next product's operand: the second block's input register
    # takes the first block's product directly (the flip-flop is gone)
    cells = {"m1": _mult([20], [22], [40]), "fa0": _tff(10, 20), "fb0": _tff(12, 22), "pr": _tff(40, 41),
             "m2": _mult([41], [], [60])}
    packed = timing.pack_mult_regs(_ecp5_netlist(cells), output=False)
    assert packed == [{"mult": "m1", "A": 1, "B": 1}, {"mult": "m2", "A": 1}]
    assert cells["m2"]["connections"]["A0"] == [40] and "pr" not in cells
    # with output registers: the first block takes the product register, so the second block's
    # operand comes from a block, not a flip-flop, and stays (either way one register, the same circuit)
    cells = {"m1": _mult([20], [22], [40]), "fa0": _tff(10, 20), "fb0": _tff(12, 22), "pr": _tff(40, 41),
             "m2": _mult([41], [], [60])}
    packed = timing.pack_mult_regs(_ecp5_netlist(cells))
    assert packed == [{"mult": "m1", "A": 1, "B": 1, "P": 1}]
    assert cells["m1"]["connections"]["P0"] == [41] and cells["m2"]["connections"]["A0"] == [41]
    # a signed operand: its sign bit's flip-flop drives the top bits; the input register takes its D
    cells = {"m": _mult([20, 21, 21, 21], [], [40]), "fa0": _tff(10, 20), "fs": _tff(11, 21)}
    assert timing.pack_mult_regs(_ecp5_netlist(cells), output=False) == [{"mult": "m", "A": 4}]
    assert [cells["m"]["connections"][f"A{i}"] for i in range(4)] == [[10], [11], [11], [11]]
    assert set(cells) == {"m"}


@pytest.mark.parametrize("case", ["logic_between", "reset", "two_enables", "other_clock"])
def test_mult_input_registers_left_alone(case):
    cells = {"m": _mult([20, 21], [], [40]), "fa0": _tff(10, 20), "fa1": _tff(11, 21)}
    if case == "logic_between":  # an operand bit from a LUT
        cells["fa1"] = _lut([11], 21)
    else:
        cells["fa1"] = _tff(11, 21, **_FF_NOT_PACKABLE[case])
    before = json.dumps(cells, sort_keys=True)
    assert timing.pack_mult_regs(_ecp5_netlist(cells)) == []
    assert json.dumps(cells, sort_keys=True) == before


def test_instance_types_name_parameterised_copies_by_their_module():
    """A parameterised module's copy is named by its module, not by its parameters (the level
    summary once listed a module "DATA_WIDTH=s32'..." for one)."""
    def cell(t):
        return {"type": t}
    hier = {"modules": {
        "top": {"cells": {"a": cell("$paramod\\axis_fifo\\DATA_WIDTH=s32'00000000000000000000000000001000"),
                          "b": cell("$paramod$0123abcd\\calprob_pe"), "c": cell("\\kmem_regs"),
                          "d": cell("$and")}},
        "$paramod\\axis_fifo\\DATA_WIDTH=s32'00000000000000000000000000001000": {"cells": {}},
        "$paramod$0123abcd\\calprob_pe": {"cells": {"r": cell("rnd_shift")}},
        "\\kmem_regs": {"cells": {}}, "rnd_shift": {"cells": {}}}}
    assert timing.instance_types(hier, "top") == {"a": "axis_fifo", "b": "calprob_pe", "b r": "rnd_shift",
                                                  "c": "kmem_regs"}


def test_harness_registers_every_port():
    text = timing.harness("dut_mod", {"W": 3}, [("clk", "input", 1), ("a", "input", 3), ("b", "input", 1),
                                                ("y", "output", 2)])
    assert "dut_mod #(.W(3)) dut (" in text
    assert ".a(in_reg[2:0])" in text and ".b(in_reg[3:3])" in text and ".y(out_bus[1:0])" in text
    assert "reg [3:0] in_chain = 0, in_reg = 0;" in text and "reg [1:0] out_reg = 0;" in text


def test_level_flow_maps_to_lut6_at_most(tmp_path, monkeypatch):
    """The logic-level run synthesises with -nowidelut in every synth_xilinx step (a per-cell count
    of ABC's LUT7/LUT8 chains would read each as three or four levels); make synth keeps the default."""
    from pymodel.hw import synth

    steps = synth.xilinx_steps("t", flatten=True, widelut=False)
    runs = [s for s in steps if s.startswith("synth_xilinx")]
    assert len(runs) >= 2 and all("-nowidelut" in s for s in runs)
    assert not any("-nowidelut" in s for s in synth.xilinx_steps("t", flatten=True))
    seen = {}

    def record(*a, **kw):
        seen.update(kw)
        raise RuntimeError("stop before Yosys")

    monkeypatch.setattr(timing, "prepare", lambda *a: [])
    monkeypatch.setattr(timing, "_yosys", lambda *a: None)
    monkeypatch.setattr(synth, "xilinx_steps", record)
    with pytest.raises(RuntimeError, match="stop before Yosys"):
        timing.levels(tmp_path, "calprob_pe", {})
    assert seen.get("widelut") is False and seen.get("flatten") is True


needs_tools = pytest.mark.skipif(shutil.which("yosys") is None, reason="yosys is installed by make setup")


@needs_tools
def test_quick_flow(tmp_path):
    """The reference and one PE placed on ECP5, the PE's logic levels in the UltraScale+ netlist."""
    assert timing.main(["--quick", "--out-dir", str(tmp_path)]) == 0
    s = json.loads((tmp_path / "summary.json").read_text())
    ref, pe = s["ecp5"]["reference"], s["ecp5"]["calprob_pe"]
    assert s["fmax_mhz"]["reference"] == ref["fmax_mhz"] > 50
    assert 0 < pe["fmax_mhz"] and s["ratio_to_reference"]["calprob_pe"] == round(pe["fmax_mhz"] / ref["fmax_mhz"], 3)
    # the PE is really there: its multipliers are placed (three |d| products, two Phi, A Phi)
    assert pe["utilization"].get("MULT18X18D", 0) >= 6
    cp = pe["critical_path"]
    # (with the multipliers' input registers packed, the path may be a block's clock-to-out and a route)
    assert cp["total_ns"] > 0 and cp["logic_ns"] > 0
    # the SDF analysis of the same seed: its worst path is nextpnr's, then worse-first, one per register
    tp = pe["top_paths"]
    assert 2 <= len(tp) <= timing.TOP_PATHS and tp[0]["total_ns"] == pytest.approx(cp["total_ns"], abs=0.01)
    ns = [p["total_ns"] for p in tp]
    assert len({p["to"] for p in tp}) == len(tp) and ns == sorted(ns, reverse=True)
    assert max(p["total_ns"] for p in pe["worst_by_stage"].values()) == tp[0]["total_ns"]
    # every seed's worst path is kept, the median seed's being the design's critical path
    assert len(pe["critical_by_seed"]) == len(pe["fmax_by_seed"]) and pe["critical_by_seed"][pe["paths_seed"] - 1] == cp
    # the harness's four pins where HARNESS_PINS says: the left edge's I/O tile at row 47
    for d in (ref, pe):
        assert sorted(d["harness_pins"]) == sorted(timing.HARNESS_PINS)
        assert {p["bel"].rsplit("/", 1)[0] for p in d["harness_pins"].values()} == {"X0/Y47"}, d["harness_pins"]
    # the budget: every register-to-register path of the PE within 8 levels
    assert s["logic_levels"]["calprob_pe"] <= timing.MAX_LEVELS, s["logic_level_paths"]["calprob_pe"]


def test_harness_pins_locked_to_the_left_edge_between_the_dsp_rows():
    """Every pin of the harness has a LOCATE (nextpnr stops on a port without one), each on its own
    ball (where nextpnr puts them: test_quick_flow)."""
    text = timing.harness("dut_mod", {}, [("clk", "input", 1), ("a", "input", 1), ("y", "output", 1)])
    header = text.split(");", 1)[0]
    pins = re.findall(r"(?:input|output)\s+wire\s+(\w+)", header)
    lpf = timing.harness_lpf()
    located = re.findall(r'LOCATE COMP "(\w+)" SITE "(\w+)";', lpf)
    assert sorted(p for p, _ in located) == sorted(pins) == sorted(timing.HARNESS_PINS)
    assert len(lpf.splitlines()) == len(located) == len({b for _, b in located})


def test_placement_measures_each_multiplier_to_the_farthest_load_of_its_product():
    """From a placed netlist: pins with ball and BEL, a block's distance to the farthest cell on any
    of its P bits (|dx| + |dy|, worked out by hand below), and the fabric's rows."""
    def cell(typ, bel, conns, dirs, attrs=None):
        return {"type": typ, "attributes": {"NEXTPNR_BEL": bel, **(attrs or {})}, "connections": conns,
                "port_directions": dirs}

    cells = {
        "m1": cell("MULT18X18D", "X10/Y34/MULT18_R13C4", {"A0": [2], "P0": [3], "P1": [4]},
                   {"A0": "input", "P0": "output", "P1": "output"}),
        "m2": cell("MULT18X18D", "X20/Y58/MULT18_R13C4", {"P0": [5]}, {"P0": "output"}),
        "f1": cell("TRELLIS_FF", "X12/Y40/FF0", {"M": [3], "Q": [6]}, {"M": "input", "Q": "output"}),  # 2 + 6
        "f2": cell("TRELLIS_FF", "X10/Y44/FF1", {"M": [4], "Q": [7]}, {"M": "input", "Q": "output"}),  # 0 + 10
        "f3": cell("TRELLIS_FF", "X21/Y58/FF0", {"M": [5], "Q": [8]}, {"M": "input", "Q": "output"}),  # 1 + 0
        "c1": cell("TRELLIS_COMB", "X12/Y40/SLICEA", {"A": [6], "F": [2]}, {"A": "input", "F": "output"}),
        "sin$tr_io": cell("TRELLIS_IO", "X0/Y47/PIOB", {"O": [9]}, {"O": "output"}, {"LOC": "F1"}),
    }
    p = timing.placement({"modules": {"top": {"cells": cells}}})
    assert p["harness_pins"] == {"sin": {"ball": "F1", "bel": "X0/Y47/PIOB"}}
    assert p["mult_to_farthest_load_tiles"] == {"median": 5.5, "max": 10, "blocks": 2}
    assert p["mult_rows"] == [34, 58]
    assert p["fabric_rows_p10_p50_p90"] == [40, 44, 58]
