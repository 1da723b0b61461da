"""The worst register-to-register paths of a routed ECP5 design, one per endpoint register, from
the SDF that nextpnr writes (``--sdf``).

nextpnr's JSON report gives one critical path per clock; ``make timing`` also wants the next nine,
each ending in a different register, and the worst path into every stage, so that a user sees every
place that limits the clock and not only the first. This is a static timing analysis over the
routed delays nextpnr itself back-annotates:

* start points: a clocked cell's clock-to-output arcs (a flip-flop's CLK -> Q, a block RAM's CLKA ->
  DO, a MULT18X18D with input registers' CLK0 -> P);
* arcs: every INTERCONNECT (a routed net, source pin to sink pin) and every combinational IOPATH;
* end points: every data pin with a setup check against a clock pin (SETUPHOLD), the path's delay
  being its arrival plus that setup time;
* delays: the slow corner (the last of each ``min:typ:max`` triple), which is the value nextpnr's own
  timing report uses; the clock network is taken as ideal, as in that report (its routed clock nets
  carry zero delay in the SDF).

The result is checked against nextpnr's critical path in :func:`timing.ecp5`: the two must give the
same worst delay, or the run fails rather than print paths of a different analysis.
"""

from __future__ import annotations

import re
from collections import defaultdict, deque
from pathlib import Path

CLOCK_PINS = {"CLK", "CLK0", "CLK1", "CLK2", "CLK3", "CLKA", "CLKB", "WCK"}

_CELLTYPE = re.compile(r'\(CELLTYPE "([^"]*)"\)')
_INSTANCE = re.compile(r"\(INSTANCE\s*((?:\\.|[^)\s])*)\s*\)")
_INTERCONNECT = re.compile(r"\(INTERCONNECT\s+((?:\\.|\S)+)\s+((?:\\.|\S)+)\s+\(([^)]*)\)\s*\(([^)]*)\)")
_IOPATH = re.compile(r"\(IOPATH\s+(\S+)\s+(\S+)\s+\(([^)]*)\)\s*\(([^)]*)\)")
_SETUPHOLD = re.compile(r"\(SETUPHOLD\s+\((?:posedge|negedge)\s+(\S+)\)\s+\((?:posedge|negedge)\s+(\S+)\)\s+"
                        r"\(([^)]*)\)\s*\(([^)]*)\)")
_ESC = re.compile(r"\\(.)")
_FF_SUFFIX = re.compile(r"_TRELLIS_FF_Q(_\d+)?$")
# a multiplier block is named by the net of one of its product bits: the register it feeds, or the
# product's own name
_MULT_SUFFIX = re.compile(r"(_TRELLIS_FF_Q(_\d+)?_DI)?_MULT18X18D_P\d+$")


def _slow(*triples: str) -> float:
    """The slow-corner delay in ns of SDF triples ``min:typ:max`` (ps); 0 for an empty one."""
    best = 0.0
    for t in triples:
        if t.strip():
            best = max(best, float(t.split(":")[-1]))
    return best / 1000.0


def _unescape(name: str) -> str:
    return _ESC.sub(r"\1", name)


def _split_pin(ref: str) -> tuple[str, str]:
    """``inst/pin`` (the SDF's DIVIDER is ``/``; an escaped ``\\/`` belongs to the name)."""
    i = len(ref) - 1
    while i >= 0:
        if ref[i] == "/" and (i == 0 or ref[i - 1] != "\\"):
            return _unescape(ref[:i]), ref[i + 1:]
        i -= 1
    raise ValueError(f"sdf: no pin in {ref!r}")


def parse(path: Path) -> dict:
    """The timing graph of an SDF file: arcs, launch arcs, setup checks and each instance's type."""
    celltype: dict[str, str] = {}
    arcs: list[tuple[tuple[str, str], tuple[str, str], float, str]] = []
    launch: list[tuple[str, str, float]] = []  # (instance, output pin, clock-to-out)
    setup: list[tuple[str, str, float]] = []  # (instance, data pin, setup)
    ctype = inst = None
    for line in Path(path).read_text().splitlines():
        s = line.strip()
        if s.startswith("(CELLTYPE"):
            ctype, inst = _CELLTYPE.match(s).group(1), None
        elif s.startswith("(INSTANCE"):
            inst = _unescape(_INSTANCE.match(s).group(1))
            celltype[inst] = ctype
        elif s.startswith("(INTERCONNECT"):
            m = _INTERCONNECT.match(s)
            src, dst = _split_pin(m.group(1)), _split_pin(m.group(2))
            if dst[1] not in CLOCK_PINS:  # the clock network is ideal
                arcs.append((src, dst, _slow(m.group(3), m.group(4)), "routing"))
        elif s.startswith("(IOPATH"):
            m = _IOPATH.match(s)
            a, b = m.group(1), m.group(2)
            d = _slow(m.group(3), m.group(4))
            if a in CLOCK_PINS:
                launch.append((inst, b, d))
            else:
                arcs.append(((inst, a), (inst, b), d, "logic"))
        elif s.startswith("(SETUPHOLD"):
            m = _SETUPHOLD.match(s)
            if m and m.group(2) in CLOCK_PINS:
                setup.append((inst, m.group(1), _slow(m.group(3))))
    if not launch or not setup:
        raise ValueError(f"sdf: {path} has no clocked cells")
    return {"celltype": celltype, "arcs": arcs, "launch": launch, "setup": setup}


def register(inst: str) -> str:
    """The register (bus) a cell belongs to: nextpnr names a flip-flop by the net it drives
    (``dut.x.count_reg_TRELLIS_FF_Q_3`` is a bit of ``dut.x.count_reg``); a MULT18X18D with its
    input registers by the product it forms (``dut.x.p_TRELLIS_FF_Q_DI_MULT18X18D_P30`` is
    ``dut.x.p (MULT18X18D)``, the block whose product register is ``dut.x.p``)."""
    if _MULT_SUFFIX.search(inst):
        return _MULT_SUFFIX.sub("", inst) + " (MULT18X18D)"
    return _FF_SUFFIX.sub("", inst)


def stage(reg: str) -> str:
    """The module instance a register sits in, relative to the design (``dut``); the timing harness
    outside it. (A harness input register is named by the port it drives, ``dut.<port>``, and so
    counts as the design's top.)"""
    if not reg.startswith("dut."):
        return "timing_harness"
    parts = re.split(r"\.(?![^\[]*\])", reg)  # dots outside brackets
    return ".".join(parts[1:-1]) or "(top)"


def worst_paths(sdf: dict, count: int = 10) -> dict:
    """The ``count`` worst paths, each into a different endpoint register, and the worst path into
    every stage. A path: from / to register, stages, cells, logic vs routing ns and total ns."""
    succ: dict[tuple, list] = defaultdict(list)
    indeg: dict[tuple, int] = defaultdict(int)
    for src, dst, d, kind in sdf["arcs"]:
        succ[src].append((dst, d, kind))
        indeg[dst] += 1
        indeg.setdefault(src, 0)
    arrival: dict[tuple, float] = {}
    pred: dict[tuple, tuple | None] = {}
    for inst, pin, d in sdf["launch"]:
        node = (inst, pin)
        indeg.setdefault(node, 0)
        if d > arrival.get(node, -1.0):
            arrival[node], pred[node] = d, None
    queue = deque(n for n, k in indeg.items() if k == 0)
    done = 0
    while queue:
        n = queue.popleft()
        done += 1
        a = arrival.get(n)
        for dst, d, kind in succ.get(n, ()):
            if a is not None and a + d > arrival.get(dst, -1.0):
                arrival[dst], pred[dst] = a + d, (n, d, kind)
            indeg[dst] -= 1
            if indeg[dst] == 0:
                queue.append(dst)
    loops = len(indeg) - done
    if loops:
        raise ValueError(f"sdf: {loops} pins on combinational loops")
    ends = []
    for inst, pin, s in sdf["setup"]:
        a = arrival.get((inst, pin))
        if a is not None:
            ends.append((a + s, inst, pin, s))
    ends.sort(key=lambda e: -e[0])

    def trace(total, inst, pin, s) -> dict:
        logic, routing, cells, node = s, 0.0, 0, (inst, pin)
        while pred[node] is not None:
            prev, d, kind = pred[node]
            if kind == "logic":
                logic += d
                cells += 1
            else:
                routing += d
            node = prev
        logic += arrival[node]  # the clock-to-out
        start = register(node[0])
        end = register(inst)
        return {"from": start, "to": end, "from_stage": stage(start), "to_stage": stage(end),
                "from_cell": sdf["celltype"].get(node[0], "?"), "to_cell": sdf["celltype"].get(inst, "?"),
                "logic_cells": cells, "logic_ns": round(logic, 3), "routing_ns": round(routing, 3),
                "total_ns": round(total, 3)}

    top, seen, by_stage = [], set(), {}
    for e in ends:
        reg = register(e[1])
        st = stage(reg)
        if st not in by_stage:
            by_stage[st] = trace(*e)
        if reg not in seen and len(top) < count:
            seen.add(reg)
            top.append(trace(*e))
    return {"top_paths": top, "worst_by_stage": by_stage, "endpoints": len(ends)}
