"""Mutation check of the kmem_top testbench: each mutation below breaks one behaviour of the RTL;
the testbench (Icarus, Exp5, K_MAX = 8) must fail on every one. Run from the repository root:

    .venv/bin/python tb/kmem_top/mutate.py

Each source file is restored after its run (also on errors or Ctrl-C). Prints KILLED / SURVIVED per
mutation and exits 1 if any survived.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
CASE = "tb/kmem_top/test_kmem_top.py::test_kmem_top[icarus-exp5-8-128]"
MUTATIONS = [
    ("refused writes accepted", "rtl/kmem_regs.v",
     "wresp = busy_now ? RESP_SLVERR : RESP_OKAY;", "wresp = RESP_OKAY;"),
    ("x and z swapped", "rtl/point_unpack.v",
     "{rec[2*8*EB +: BW_Z], rec[8*EB +: BW_Z], rec[0 +: BW_Z]}",
     "{rec[0 +: BW_Z], rec[8*EB +: BW_Z], rec[2*8*EB +: BW_Z]}"),
    ("read errors ignored", "rtl/kmem_top.v", "&& dma_err && !wr_started_reg;", "&& 1'b0;"),
    ("no alignment check", "rtl/kmem_top.v",
     "buf_ok = a[5:0] == 6'd0 && e <= SPACE;", "buf_ok = e <= SPACE;"),
    ("weight from the wrong lane", "rtl/param_load.v",
     "wr_w_reg <= rec[6*EW +: BW_PI];", "wr_w_reg <= rec[5*EW +: BW_PI];"),
    ("DROPPED from the wrong word", "rtl/kmem_top.v",
     "if (word_cnt_reg == {1'b0, k_active, 3'b000}) begin", "if (word_cnt_reg == {1'b0, k_active, 3'b001}) begin"),
]


def main() -> int:
    survived = 0
    for what, rel, old, new in MUTATIONS:
        path = ROOT / rel
        src = path.read_text()
        if old not in src:
            print(f"STALE    {what}: the original text is no longer in {rel}")
            survived += 1
            continue
        path.write_text(src.replace(old, new, 1))
        try:
            r = subprocess.run([sys.executable, "-m", "pytest", "-x", "-q", CASE], cwd=ROOT, capture_output=True)
        finally:
            path.write_text(src)
        killed = r.returncode != 0
        survived += not killed
        print(f"{'KILLED  ' if killed else 'SURVIVED'} {what} ({rel})", flush=True)
    return 1 if survived else 0


if __name__ == "__main__":
    sys.exit(main())
