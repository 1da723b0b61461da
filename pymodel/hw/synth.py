"""`make synth`: Yosys synth_xilinx (UltraScale+) of the KmEM IP or core with the parameters of a spec
preset; prints LUT/FF/DSP/BRAM counts against the ZCU102 and the paper's Table II, and the
longest combinational path (ltp), and fails on latches or combinational loops."""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
import time
from pathlib import Path

from .. import paper
from ..apps.io import write_json
from ..core import spec
from .simenv import RTL, RTL_MODULES

SOURCES = RTL_MODULES
# BRAM in RAMB36 tiles, the unit the counts here use (a RAMB18 is half): the XCZU9EG has 912, i.e.
# 1,824 RAMB18s, the figure the paper's Table II lists as available
ZCU102 = {"LUT": 274_080, "FF": 548_160, "DSP": 2_520, "BRAM": 912}
DEFAULT_SH_U = -4  # the RTL default (kmem_top, kmem_core, calprob, calprob_pe)
# GAME at K = 128 (Table II), fractions
PAPER_TABLE2 = {key.upper(): v / 100.0 for key, v in paper.TABLE2.items()}


def lut_mul_steps(synth: str, width: int) -> list[str]:
    """synth_xilinx's steps up to its coarse label with every product whose narrower operand has at
    most ``width`` bits (after wreduce) kept out of the DSP48E2s: the cell is renamed so that
    mul2dsp does not match it, and synth_xilinx's own last step of map_dsp names it $mul again,
    so that it is built from LUTs and carry chains like any product too small for a DSP."""
    sel = f"t:$mul r:A_WIDTH<={width} %i t:$mul r:B_WIDTH<={width} %i %u"
    return [f"{synth} -run begin:map_dsp", f"chtype -set $__soft_mul {sel}", f"{synth} -run map_dsp:coarse"]


def xilinx_steps(top: str, share: bool = False, flatten: bool = False, lut_mul: int | None = None,
                 widelut: bool = True) -> list[str]:
    """synth_xilinx -family xcup, by default without its SAT-based `share` pass; ``lut_mul``: the
    products with an operand of at most that many bits in LUTs (a DSP-for-LUT trade, issue 12);
    ``widelut=False``: LUT6 at most (`-nowidelut`: no LUT7/LUT8 built from LUT6s and MUXF7/F8/F9),
    the mapping of the logic-level proxy (make timing)."""
    # hierarchical by default: every module is synthesised once per parameter set, so the 128
    # identical PEs and accumulator sets cost one synthesis each, and stat sums the hierarchy
    synth = (f"synth_xilinx -family xcup -top {top}" + (" -flatten" if flatten else "")
             + ("" if widelut else " -nowidelut"))
    to_coarse = lut_mul_steps(synth, lut_mul) if lut_mul else [f"{synth} -run begin:coarse"]
    if share:
        return [*to_coarse, f"{synth} -run coarse:"]
    # synth_xilinx with its coarse step minus `share` (SAT-based resource sharing), which ran for
    # over 20 minutes at K_MAX = 128 without finishing; the RTL shares what matters by hand
    return [*to_coarse,
            "techmap -map +/cmp2lut.v -map +/cmp2lcu.v -D LUT_WIDTH=6", "alumacc", "opt", "memory -nomap",
            "opt_clean",
            f"{synth} -run map_memory:"]


def script(preset: str, k_max: int, top: str = "kmem_top", share: bool = False, flatten: bool = False,
           lut_mul: int | None = None, phi_logic: int | None = None) -> str:
    srcs = " ".join(str(RTL / f"{m}.v") for m in SOURCES[top])
    params = spec.rtl_parameters(top, preset, k_max)
    if phi_logic is not None:  # the RTL's default otherwise
        params["PHI_LOGIC"] = phi_logic
    # Yosys 0.23's chparam cannot parse a negative value; the only negative one (SH_U = -4, a left
    # shift, Exp3 and Exp5) is the RTL default, so it is left to the default
    if params.get("SH_U", 0) < 0:
        if params["SH_U"] != DEFAULT_SH_U:
            raise ValueError(f"SH_U = {params['SH_U']}: Yosys cannot set negative parameters")
        del params["SH_U"]
    chp = " ".join(f"-set {k} {v}" for k, v in params.items())
    steps = xilinx_steps(top, share, flatten, lut_mul)
    return "\n".join([
        f"read_verilog -sv -I{RTL} {srcs}",
        f"chparam {chp} {top}",
        *steps,
        "check -assert",
        # a top with parameters can come out of synthesis as $paramod$...: give it its name back
        f"rename -top {top}",
        f"tee -o stat.txt stat -top {top}",
        # logic depth between registers: the longest chain of LUT, carry, wide-mux and DSP cells, in
        # every module (flip-flops, SRLs, RAMs and submodule instances end a path; ltp -noff alone
        # only knows Yosys' internal flip-flop types, not FDRE & co.)
        "tee -o ltp.txt ltp -noff w:* t:LUT* t:INV t:CARRY* t:MUXF* t:DSP48E2",
    ]) + "\n"


def parse_stat(text: str) -> dict:
    # a hierarchical design: the totals over the hierarchy follow its "design hierarchy" heading
    if "=== design hierarchy ===" in text:
        text = text.split("=== design hierarchy ===", 1)[1]
    cells = {m.group(1): int(m.group(2)) for m in re.finditer(r"^\s+(\w+)\s+(\d+)\s*$", text, re.M)}
    # INV cells are LUT1s to the place-and-route (where it cannot fold them into a neighbour)
    lut = sum(v for k, v in cells.items() if re.fullmatch(r"LUT[1-6]|INV", k))
    ff = sum(v for k, v in cells.items() if re.fullmatch(r"FD[CPRSE]E?", k))
    bram = cells.get("RAMB36E2", 0) + 0.5 * cells.get("RAMB18E2", 0)
    lutram = sum(v for k, v in cells.items() if k.startswith("RAM") and not k.startswith("RAMB"))
    return {"LUT": lut, "FF": ff, "DSP": cells.get("DSP48E2", 0), "BRAM": bram, "LUTRAM_cells": lutram,
            "SRL": cells.get("SRL16E", 0) + cells.get("SRLC32E", 0), "cells": cells}


def module_name(yosys_name: str) -> str:
    """The module a Yosys module name stands for: \\axis_fifo, axis_fifo, a parameterised copy
    $paramod\\axis_fifo\\DATA_WIDTH=... (its parameters after the name) or $paramod$<hash>\\axis_fifo."""
    parts = yosys_name.split("\\")
    return parts[1] if parts[0].startswith("$paramod") and len(parts) > 1 else parts[-1]


def module_label(yosys_name: str) -> str:
    """module_name, with the parameters a $paramod copy's name carries, their values decoded:
    "axis_pingpong (DATA_WIDTH=128)" for $paramod\\axis_pingpong\\DATA_WIDTH=s32'0...010000000."""
    parts = yosys_name.split("\\")
    params = []
    if parts[0].startswith("$paramod") and len(parts) > 2:
        for p in parts[2:]:
            key, _, val = p.partition("=")
            m = re.fullmatch(r"(s?)(\d+)'([01]+)", val)
            if m:
                v = int(m.group(3), 2)
                if m.group(1) and m.group(3)[0] == "1":
                    v -= 1 << int(m.group(2))
                val = str(v)
            params.append(f"{key}={val}")
    name = module_name(yosys_name)
    return f"{name} ({', '.join(params)})" if params else name


def parse_modules(text: str) -> list[dict]:
    """Per-module counts of a hierarchical stat (one instance each) with the number of instances
    in the whole design (the hierarchy's counts multiplied down from the top)."""
    if "=== design hierarchy ===" not in text:
        return []
    per_module, hier = text.split("=== design hierarchy ===", 1)
    parts = re.split(r"^=== (.+) ===$", per_module, flags=re.M)
    stats = {parts[i].strip(): parse_stat(parts[i + 1]) for i in range(1, len(parts), 2)}
    # "   top   1" / "     child   N": two spaces of indent per level, counts per parent instance
    instances: dict[str, int] = {}
    stack: list[int] = []
    for m in re.finditer(r"^( +)(\S+)\s+(\d+)\s*$", hier.split("Number of wires")[0], re.M):
        depth = (len(m.group(1)) - 3) // 2
        mult = int(m.group(3)) * (stack[depth - 1] if depth else 1)
        del stack[depth:]
        stack.append(mult)
        instances[m.group(2)] = instances.get(m.group(2), 0) + mult
    rows = []
    for name, st in stats.items():
        cells = st["cells"]
        rows.append({"module": module_label(name), "instances": instances.get(name, 0), "LUT": st["LUT"],
                     "FF": st["FF"], "DSP": st["DSP"], "SRL": st["SRL"], "RAMB18": cells.get("RAMB18E2", 0),
                     "RAMB36": cells.get("RAMB36E2", 0)})
    return sorted(rows, key=lambda r: -r["instances"] * r["LUT"])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m pymodel.hw.synth", description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="exp5")
    ap.add_argument("--k", type=int, default=128)
    ap.add_argument("--top", default="kmem_top", choices=sorted(SOURCES))
    ap.add_argument("--share", action="store_true", help="run Yosys' SAT-based share pass (slow at large K)")
    ap.add_argument("--flatten", action="store_true",
                    help="flatten before synthesis (one netlist: cross-module optimisation, far slower at large K)")
    ap.add_argument("--lut-mul", type=int, default=0, metavar="W",
                    help="build every product with an operand of at most W bits from LUTs, not a DSP48E2 "
                         "(8: CollectStat's; 9: also the PE's |d| products; 0: none, the default)")
    ap.add_argument("--phi-logic", type=int, choices=range(4), metavar="N",
                    help="CalProb's phi look-ups a PE reads from the table in logic instead of block RAM, 0..3 "
                         "(PHI_LOGIC, rtl/calprob.v; the RTL's default, 1, if not given)")
    ap.add_argument("--out-dir", default="out/synth")
    a = ap.parse_args(argv)
    if a.lut_mul < 0:
        ap.error("--lut-mul must be >= 0")
    if a.phi_logic is not None and "calprob" not in SOURCES[a.top]:
        ap.error(f"--phi-logic: {a.top} has no CalProb")
    out = Path(a.out_dir) / (f"{a.top}-{a.preset}-k{a.k}{'-flat' if a.flatten else ''}"
                             + (f"-lutmul{a.lut_mul}" if a.lut_mul else "")
                             + (f"-philogic{a.phi_logic}" if a.phi_logic is not None else ""))
    out.mkdir(parents=True, exist_ok=True)
    (out / "synth.ys").write_text(script(a.preset, a.k, a.top, a.share, a.flatten, a.lut_mul or None,
                                         a.phi_logic))
    t0 = time.perf_counter()
    r = subprocess.run(["yosys", "-q", "-l", "yosys.log", "synth.ys"], cwd=out)
    wall = time.perf_counter() - t0
    log = (out / "yosys.log").read_text(errors="replace")
    if r.returncode != 0:
        print(f"synth: yosys failed (see {out / 'yosys.log'})", file=sys.stderr)
        return 1
    st = parse_stat((out / "stat.txt").read_text())
    latches = [k for k in st["cells"] if k in ("LDCE", "LDPE") or "DLATCH" in k]
    if latches or re.search(r"^Latch inferred", log, re.M):
        print(f"synth: a latch was inferred ({latches or 'see yosys.log'})", file=sys.stderr)
        return 1
    paths = [(int(n), mod) for mod, n in
             re.findall(r"Longest topological path in (\S+) \(length=(\d+)\)", (out / "ltp.txt").read_text())]
    st["ltp"], st["ltp_module"] = max(paths) if paths else (None, None)
    st["wall_s"] = round(wall, 1)
    mode = ("flattened" if a.flatten else "hierarchical") + (
        f"; products with an operand of <= {a.lut_mul} bits in LUTs" if a.lut_mul else "") + (
        f"; PHI_LOGIC = {a.phi_logic}" if a.phi_logic is not None else "")
    print(f"Yosys synth_xilinx -family xcup, {a.top} ({mode}), {a.preset}, K_MAX = {a.k} ({wall:.0f} s)")
    print("| resource | used | ZCU102 | share | paper (GAME, K=128) |")
    print("|---|---:|---:|---:|---:|")
    for key in ("LUT", "FF", "DSP", "BRAM"):
        print(f"| {key} | {st[key]:g} | {ZCU102[key]:,} | {st[key] / ZCU102[key]:.1%} | {PAPER_TABLE2[key]:.0%} |")
    print(f"longest combinational path (ltp): {st['ltp']} cells (in {st['ltp_module']}); SRLs {st['SRL']}, "
          f"LUT-RAM cells {st['LUTRAM_cells']}")
    st["modules"] = parse_modules((out / "stat.txt").read_text())
    if st["modules"]:
        print("| module | instances | LUT | FF | DSP | SRL | RAMB18 | RAMB36 |  (per instance)")
        print("|---|---:|---:|---:|---:|---:|---:|---:|")
        for r in st["modules"]:
            print(f"| {r['module']} | {r['instances']} | {r['LUT']} | {r['FF']} | {r['DSP']} | {r['SRL']} | "
                  f"{r['RAMB18']} | {r['RAMB36']} |")
    write_json(out / "synth.json", {"top": a.top, "preset": a.preset, "k_max": a.k, "share": a.share,
                                    "flatten": a.flatten, "lut_mul": a.lut_mul, "phi_logic": a.phi_logic, **st})
    return 0


if __name__ == "__main__":
    sys.exit(main())
