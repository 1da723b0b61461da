"""Mutation check of the testbenches: each mutation below breaks one behaviour of the RTL, and the
testbench it names (on Icarus) must fail on every one. Run from the repository root:

    .venv/bin/python tb/mutate.py [--only TEXT] [--list] [--timeout SECONDS]

Each source file is restored after its run (also on errors, Ctrl-C or SIGTERM). Prints KILLED / SURVIVED per
mutation and exits 1 if any survived (or if a mutation's original text is gone: STALE). A testbench
still running after --timeout seconds (default 3600; the unmutated selections here take minutes) is
stopped with its simulator and the mutation counts as killed, printed "KILLED ... (timed out ...)": a
mutation that wedges a handshake can leave a testbench waiting forever on a stream, and a testbench
that does not pass has caught it.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
# the pytest selection that must fail: one kmem_top case (Icarus, Exp5, K_MAX = 8), or a module's
# testbench on Icarus (every parameter set)
TOP = ["tb/kmem_top/test_kmem_top.py::test_kmem_top[icarus-exp5-8-128]"]


def icarus(tb: str) -> list[str]:
    return [tb, "-k", "icarus"]


MUTATIONS = [
    ("refused writes accepted", "rtl/kmem_regs.v",
     "wire cfg_ok = app && !busy_now;", "wire cfg_ok = app;", TOP),
    ("x and z swapped", "rtl/point_unpack.v",
     "{rec[2*8*EB +: BW_Z], rec[8*EB +: BW_Z], rec[0 +: BW_Z]}",
     "{rec[0 +: BW_Z], rec[8*EB +: BW_Z], rec[2*8*EB +: BW_Z]}", TOP),
    ("read errors ignored", "rtl/kmem_top.v", "wire dma_cancel = can_cancel_reg && dma_err;",
     "wire dma_cancel = 1'b0;", TOP),
    ("no alignment check", "rtl/kmem_top.v",
     "buf_step1 = {a[5:0] == 6'd0 && (a >> ADDR_WIDTH) == 64'd0,", "buf_step1 = {(a >> ADDR_WIDTH) == 64'd0,",
     TOP),
    ("weight from the wrong lane", "rtl/param_load.v",
     "wr_w_reg <= rec[6*EW +: BW_PI];", "wr_w_reg <= rec[5*EW +: BW_PI];", TOP),
    ("DROPPED from the wrong word", "rtl/kmem_top.v",
     "if (word_cnt_reg == {1'b0, k_active, 3'b000}) begin", "if (word_cnt_reg == {1'b0, k_active, 3'b001}) begin",
     TOP),
    ("read beats overwritten while the consumer stalls", "rtl/axi_rd_dma.v",
     "assign out_load = !out_valid_reg || m_axis_tready;", "assign out_load = 1'b1;", icarus("tb/axi_rd_dma")),
    ("a ping-pong buffer's full flag never set (kmem_top's beat and statistics buffers)", "rtl/axis_pingpong.v",
     "        full_reg <= valid_reg;", "        full_reg <= 1'b0;", TOP),
    # the datapath: the phi ROMs, their sharing and the index clamp, the CollectStat readout
    ("readout tree selects the wrong half", "rtl/collect_stat.v",
     "cand[q] = rec_i[lv] ? cand[2*q+1] : cand[2*q];", "cand[q] = rec_i[lv] ? cand[2*q] : cand[2*q+1];",
     icarus("tb/collect_stat")),
    ("next record selected a word late", "rtl/collect_stat.v",
     "        if (field == 3'd5) begin\n            sel_rec_reg <= KIW'(rec + 1'b1);",
     "        if (field == 3'd6) begin\n            sel_rec_reg <= KIW'(rec + 1'b1);", icarus("tb/collect_stat")),
    ("readout stages loaded on every cycle, not on an emitted word", "rtl/collect_stat.v",
     "    if (emit) begin\n        for (g = 0;", "    if (1'b1) begin\n        for (g = 0;", icarus("tb/collect_stat")),
    ("readout second stage selects the wrong half", "rtl/collect_stat.v",
     "gcand[q] = rec_i[KLO+lv] ? gcand[2*q+1] : gcand[2*q];", "gcand[q] = rec_i[KLO+lv] ? gcand[2*q] : gcand[2*q+1];",
     icarus("tb/collect_stat")),
    ("record 0 read through the late multiplexer", "rtl/collect_stat.v",
     "wire [REC_BITS-1:0] sel = rec0_reg ? rec_bits[0] : sel_reg;",
     "wire [REC_BITS-1:0] sel = sel_reg;", icarus("tb/collect_stat")),
    ("tau_y read from tau_x's bits", "rtl/collect_stat.v",
     "if (fsel_reg[5]) word = word | {{(64-ACC_TAU){1'b0}}, sel[ACC_ETA+3*ACC_RHO+ACC_TAU +: ACC_TAU]};",
     "if (fsel_reg[5]) word = word | {{(64-ACC_TAU){1'b0}}, sel[ACC_ETA+3*ACC_RHO +: ACC_TAU]};",
     icarus("tb/collect_stat")),
    ("the packed product's borrow dropped (r z_y one low whenever r z_x < 0)", "rtl/collect_stat_acc.v",
     "rho_y_sum = {rho_reg[1], borrow5} + {hi5_ext, borrow5};", "rho_y_sum = {rho_reg[1], 1'b0} + {hi5_ext, 1'b0};",
     icarus("tb/collect_stat")),
    ("the packed operand's z_x zero-extended", "rtl/collect_stat.v",
     "+ {{(P_RHO+1){z2_reg[BW_Z-1]}}, z2_reg[0 +: BW_Z]};", "+ {{(P_RHO+1){1'b0}}, z2_reg[0 +: BW_Z]};",
     icarus("tb/collect_stat")),
    ("phi index not clamped", "rtl/calprob_pe.v",
     "PHI_AW'(idx_full > IDX_LAST ? IDX_LAST : idx_full)", "PHI_AW'(idx_full)", icarus("tb/calprob")),
    ("ROM port b given port a's look-up", "rtl/calprob.v",
     ".addr_b(rom_addr[(2*r+1)*PHI_AW +: PHI_AW]),", ".addr_b(rom_addr[2*r*PHI_AW +: PHI_AW]),",
     icarus("tb/calprob")),
    ("a PE's look-up in logic given its first look-up's index", "rtl/calprob.v",
     ".addr(phi_addr[j*PHI_AW +: PHI_AW]),", ".addr(phi_addr[0 +: PHI_AW]),", icarus("tb/calprob")),
    ("logic ROM reads the address a cycle early", "rtl/phi_rom_lut.v",
     "data <= phi_mem[addr_reg];", "data <= phi_mem[addr];", icarus("tb/phi_rom_lut")),
    ("logic ROM ignores its enable", "rtl/phi_rom_lut.v", "    if (en) begin", "    if (1'b1) begin",
     icarus("tb/phi_rom_lut")),
    ("ROM port b reads port a's address", "rtl/phi_rom.v",
     "read_b_reg <= phi_mem[addr_b];", "read_b_reg <= phi_mem[addr_a];", icarus("tb/phi_rom")),
    ("ROM ignores its enable", "rtl/phi_rom.v", "    if (en) begin", "    if (1'b1) begin", icarus("tb/phi_rom")),
    ("one phi table entry wrong", "rtl/phi_lut.vh",
     "phi_mem[100] = 16'd15239;", "phi_mem[100] = 16'd15238;", icarus("tb/phi_rom")),
    # A Phi's two partial products: A's high bits in a DSP48E2, its low bits from LUTs (A_DSP27)
    ("A's top LUT-multiplied bit dropped from A Phi", "rtl/calprob_pe.v",
     "for (b = 0; b < BW_AL; b = b + 1) begin", "for (b = 0; b < BW_AL - 1; b = b + 1) begin",
     icarus("tb/calprob")),
    ("A Phi's LUT partial product not carried into the DSP one", "rtl/calprob_pe.v",
     "g_hi_q14 + (BW_AH+PHI_BW)'(g_lo_q14 >> BW_AL)", "g_hi_q14", icarus("tb/calprob")),
    # far points: the far word, the key of the comparator tree in EM mode, the rescue
    ("far word ignores w = 0", "rtl/calprob_pe.v",
     "far_q[6] <= live_reg ? idx01_q5 + BW_L'(idx2_q5) : L_DEAD;", "far_q[6] <= idx01_q5 + BW_L'(idx2_q5);",
     icarus("tb/calprob")),
    ("far points dropped, not rescued", "rtl/allocate_resp.v",
     "(zero_q4 ? r_far : r_em)", "(zero_q4 ? {BW_R{1'b0}} : r_em)", icarus("tb/allocate_resp")),
    ("rescue into a dead component", "rtl/allocate_resp.v",
     "wire [BW_R-1:0] r_far = live_q4 ? r_one_hot : {BW_R{1'b0}};", "wire [BW_R-1:0] r_far = r_one_hot;",
     icarus("tb/allocate_resp")),
    # the run-time pass settings of the numerics (A_SHIFT, KM_SHIFT)
    ("A shift not clamped to SH_A_MAX", "rtl/calprob.v",
     "wire [5:0] a_sh = a_shift > 6'(SH_A_MAX) ? 6'(SH_A_MAX) : a_shift;", "wire [5:0] a_sh = a_shift;",
     icarus("tb/calprob")),
    ("K-means y scaled by x's KM_SHIFT", "rtl/calprob_pe.v",
     "BW_DIST'(prod_q3[1]) << {km_shift_reg[3:2], 1'b0};", "BW_DIST'(prod_q3[1]) << {km_shift_reg[1:0], 1'b0};",
     icarus("tb/calprob")),
    ("a PE's G_SHIFT copy not taken at its parameter write", "rtl/calprob_pe.v",
     "        g_shift_reg <= g_shift;", "        g_shift_reg <= 6'd0;", icarus("tb/calprob")),
    ("A_SHIFT register never written", "rtl/kmem_regs.v",
     "if (req_sel_reg[W_A_SHIFT]) a_shift_reg <= 6'(merge({26'd0, a_shift_reg}, req_data_reg, wmask));", "",
     icarus("tb/kmem_regs")),
]


def _terminated(signum, frame):  # noqa: ARG001 (signal handler signature)
    # SIGTERM (a job killed by a time limit) unwinds like Ctrl-C, so the finally below restores the file
    raise KeyboardInterrupt(f"signal {signum}")


def main(argv: list[str] | None = None, mutations: list | None = None, root: Path = ROOT) -> int:
    ap = argparse.ArgumentParser(prog="tb/mutate.py", description=__doc__.split("\n\n")[0])
    ap.add_argument("--only", default="", metavar="TEXT",
                    help="run only the mutations whose description or file contains TEXT")
    ap.add_argument("--list", action="store_true", help="print the mutations and their testbenches, run nothing")
    ap.add_argument("--timeout", type=float, default=3600.0, metavar="SECONDS",
                    help="stop a testbench still running after this long; the mutation counts as killed")
    args = ap.parse_args(argv)
    only = args.only
    signal.signal(signal.SIGTERM, _terminated)
    survived = 0
    for what, rel, old, new, target in MUTATIONS if mutations is None else mutations:
        if only not in what and only not in rel:
            continue
        if args.list:
            print(f"{what} ({rel}): {' '.join(target)}")
            continue
        path = root / rel
        src = path.read_text()
        if old not in src:
            print(f"STALE    {what}: the original text is no longer in {rel}")
            survived += 1
            continue
        path.write_text(src.replace(old, new, 1))
        # the testbench in a process group of its own, so that an interrupted run stops the simulator too
        proc = subprocess.Popen([sys.executable, "-m", "pytest", "-p", "no:dash", "-x", "-q", *target], cwd=root,
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
        timed_out = False
        try:
            returncode = proc.wait(timeout=args.timeout)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            returncode = proc.wait()
            timed_out = True
        except KeyboardInterrupt:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
            print(f"interrupted during '{what}': restoring {rel}", flush=True)
            return 130
        finally:
            path.write_text(src)
        killed = timed_out or returncode != 0
        survived += not killed
        why = f" (timed out after {args.timeout:g} s: testbench stopped)" if timed_out else ""
        print(f"{'KILLED  ' if killed else 'SURVIVED'} {what} ({rel}){why}", flush=True)
    return 1 if survived else 0


if __name__ == "__main__":
    sys.exit(main())
