"""The SDF path analysis of make timing (pymodel/hw/sdf_paths.py) on a hand-made routed netlist whose
worst paths are worked out by hand below; its agreement with nextpnr's own report on a real
design is checked by every placed run (timing.ecp5) and so by test_timing's quick flow."""

import pytest

from pymodel.hw import sdf_paths

# Two launching flip-flops a (clock-to-Q 0.5 ns) and b (0.4 ns) in dut.u_src, LUTs l1 (A->F 0.2, B->F
# 0.25) and l2 (A->F 0.4), endpoints c (DI, setup 0) and two bits d, d_1 of one register in
# dut.u_dst (DI setup 0.1; d's CE setup 0.15). Routes: a->l1.A 1.0, b->l1.B 0.6, l1->c 0.7,
# l1->l2 0.1, l2->d 0.2, l2->d_1 0.15, a->d.CE 0.3.
#   l1.F = max(0.5 + 1.0 + 0.2, 0.4 + 0.6 + 0.25) = 1.7 (from a)
#   c:   1.7 + 0.7 + 0            = 2.4: 1 cell, logic 0.5 + 0.2 = 0.7, routing 1.7
#   d:   1.7 + 0.1 + 0.4 + 0.2 + 0.1 = 2.5: 2 cells, logic 0.5 + 0.2 + 0.4 + 0.1 = 1.2, routing 1.3
#   d_1: 2.45 (the same register as d: listed once); d.CE: 0.5 + 0.3 + 0.15 = 0.95
FF = """  (CELL
    (CELLTYPE "TRELLIS_FF")
    (INSTANCE {name})
    (DELAY
      (ABSOLUTE
        (IOPATH CLK Q (1:2:{cq}) (1:2:{cq}))
      )
    )
    (TIMINGCHECK
      (SETUPHOLD (posedge DI) (posedge CLK) (0:0:{su}) (9:9:9))
      (SETUPHOLD (posedge CE) (posedge CLK) (0:0:150) (9:9:9))
    )
    )
"""
LUT = """  (CELL
    (CELLTYPE "TRELLIS_COMB")
    (INSTANCE {name})
    (DELAY
      (ABSOLUTE
{arcs}      )
    )
    )
"""
A = "dut.u_src.a_reg_TRELLIS_FF_Q"
B = "dut.u_src.b_reg_TRELLIS_FF_Q"
C = "dut.u_dst.c_reg_TRELLIS_FF_Q"
D0 = "dut.u_dst.d_reg_TRELLIS_FF_Q"
D1 = "dut.u_dst.d_reg_TRELLIS_FF_Q_1"
L1 = r"dut.u_dst.l1\$LUT"
L2 = r"dut.u_dst.l2\[0\]"


def _sdf(extra_routes: str = "") -> str:
    route = [("\\$gbuf/CLKO", f"{A}/CLK", 0), (f"{A}/Q", f"{L1}/A", 1000), (f"{B}/Q", f"{L1}/B", 600),
             (f"{L1}/F", f"{C}/DI", 700), (f"{L1}/F", f"{L2}/A", 100), (f"{L2}/F", f"{D0}/DI", 200),
             (f"{L2}/F", f"{D1}/DI", 150), (f"{A}/Q", f"{D0}/CE", 300)]
    lines = "".join(f"        (INTERCONNECT {s} {d} (0:0:{v}) (0:0:{v}))\n" for s, d, v in route) + extra_routes
    top = ('  (CELL\n    (CELLTYPE "top")\n    (INSTANCE )\n    (DELAY\n      (ABSOLUTE\n' + lines
           + "      )\n    )\n    )\n")
    cells = (FF.format(name=A, cq=500, su=0) + FF.format(name=B, cq=400, su=0) + FF.format(name=C, cq=500, su=0)
             + FF.format(name=D0, cq=500, su=100) + FF.format(name=D1, cq=500, su=100)
             + LUT.format(name=L1, arcs="        (IOPATH A F (0:0:200) (0:0:200))\n"
                                        "        (IOPATH B F (0:0:250) (0:0:250))\n")
             + LUT.format(name=L2, arcs="        (IOPATH A F (0:0:400) (0:0:400))\n"))
    return '(DELAYFILE\n  (SDFVERSION "3.0")\n  (DIVIDER /)\n  (TIMESCALE 1ps)\n' + top + cells + ")\n"


def test_worst_paths_by_hand(tmp_path):
    f = tmp_path / "routed.sdf"
    f.write_text(_sdf())
    r = sdf_paths.worst_paths(sdf_paths.parse(f), count=10)
    top = r["top_paths"]
    assert [p["to"] for p in top] == ["dut.u_dst.d_reg", "dut.u_dst.c_reg"]  # d_1 is d's register
    d, c = top
    assert (d["from"], d["logic_cells"], d["logic_ns"], d["routing_ns"], d["total_ns"]) == \
        ("dut.u_src.a_reg", 2, 1.2, 1.3, 2.5)
    assert (c["from"], c["logic_cells"], c["logic_ns"], c["routing_ns"], c["total_ns"]) == \
        ("dut.u_src.a_reg", 1, 0.7, 1.7, 2.4)
    assert (d["from_stage"], d["to_stage"], d["to_cell"]) == ("u_src", "u_dst", "TRELLIS_FF")
    assert set(r["worst_by_stage"]) == {"u_dst"} and r["worst_by_stage"]["u_dst"]["total_ns"] == 2.5
    assert r["endpoints"] == 4  # c.DI, d.DI, d.CE, d_1.DI (a's and b's inputs are never reached)
    assert sdf_paths.worst_paths(sdf_paths.parse(f), count=1)["top_paths"] == [d]


def test_a_combinational_loop_is_an_error(tmp_path):
    f = tmp_path / "loop.sdf"
    f.write_text(_sdf(f"        (INTERCONNECT {L2}/F {L1}/B (0:0:10) (0:0:10))\n"))
    with pytest.raises(ValueError, match="loop"):
        sdf_paths.worst_paths(sdf_paths.parse(f))


def test_names():
    assert sdf_paths.register("dut.x.count_reg_TRELLIS_FF_Q_3") == "dut.x.count_reg"
    assert sdf_paths.register("dut.x.p_TRELLIS_FF_Q_12_DI_MULT18X18D_P30") == "dut.x.p (MULT18X18D)"
    assert sdf_paths.register("dut.x.g[0].rzz_MULT18X18D_P9") == "dut.x.g[0].rzz (MULT18X18D)"
    assert sdf_paths.stage("dut.x.g[0].rzz (MULT18X18D)") == "x.g[0]"
    assert sdf_paths.stage("dut.calprob_inst.gen_pe[1].pe_inst.g_shift") == "calprob_inst.gen_pe[1].pe_inst"
    assert sdf_paths.stage("dut.a.b[2.5]") == "a"
    assert sdf_paths.stage("dut.tail_reg") == "(top)" and sdf_paths.stage("sout") == "timing_harness"
