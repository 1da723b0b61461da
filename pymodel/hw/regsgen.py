"""The register map's PeakRDL outputs, from rtl/kmem_regs.rdl (the one source; pymodel.core.regmap reads it too).

- ``sw/include/kmem_regs.h``: PeakRDL-cheader (offsets, field masks/positions/widths, reset values);
- ``rtl/kmem_top.ipxact.xml``: PeakRDL-ipxact's IEEE 1685-2014 memory map, completed here into the
  ``kmem_top`` component: its parameters and ports (read from rtl/kmem_top.v's ANSI header), and two
  bus interfaces (the AXI-Lite slave that carries the memory map, the AXI4 master), using Xilinx's
  ``aximm`` bus definition so that Vivado's IP packager recognises them;
- HTML documentation (PeakRDL-html) under ``out/regs/html`` (not committed).

``game spec --regs-write`` rewrites the committed files; tests/test_regmap.py fails when one is stale.
"""

from __future__ import annotations

import re
import tempfile
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

from ..core import regmap
from ..paths import REPO, RTL

C_HEADER = REPO / "sw" / "include" / "kmem_regs.h"
IPXACT = RTL / "kmem_top.ipxact.xml"
TOP_V = RTL / "kmem_top.v"
NS = "http://www.accellera.org/XMLSchema/IPXACT/1685-2014"
VENDOR, LIBRARY = "game-gmm", "game"  # VLNV: the PyPI project name (no domain of our own)


def c_header() -> str:
    from peakrdl_cheader.exporter import CHeaderExporter

    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "kmem_regs.h"
        CHeaderExporter().export(regmap.rdl_root(), str(path))
        body = path.read_text()
    extra = (f"// From rtl/kmem_regs.rdl by `game spec --regs-write` (PeakRDL-cheader): do not edit.\n"
             f"// AXI-Lite address bits: {regmap.addr_width()}; register offsets: KMEM_REGS_<NAME>_OFFSET below.\n")
    offsets = "".join(f"#define KMEM_REGS_{r.name}_OFFSET 0x{r.offset:02x}u\n" for r in regmap.registers())
    guard_end = body.rindex("#ifdef __cplusplus\n}")
    return extra + body[:guard_end] + offsets + "\n" + body[guard_end:]


# ------------------------------------------------------------------ IP-XACT
@dataclass(frozen=True)
class Port:
    name: str
    direction: str  # "in" | "out"
    left: str | None  # None: a scalar
    right: str | None


@dataclass(frozen=True)
class Param:
    name: str
    value: str
    desc: str


_PARAM = re.compile(r"^\s*parameter\s+(\w+)\s*=\s*([^,]+?)\s*,?\s*$")
_PORT = re.compile(r"^\s*(input|output)\s+wire\s+(?:\[([^:\]]+):([^\]]+)\]\s+)?(\w+)\s*,?\s*$")


def top_interface(path: Path = TOP_V, module: str = "kmem_top") -> tuple[list[Param], list[Port]]:
    """Parameters (with the comment lines above them) and ports of a module's ANSI header, kmem_top's
    by default.

    The header's style is this project's (one parameter or port per line, `wire` on every port): a
    line of the header that is neither, a comment nor blank is an error, so a new style is noticed."""
    text = path.read_text()
    m = re.search(rf"^module\s+{module}\s*#\s*\((.*?)^\)\s*\((.*?)^\);", text, re.S | re.M)
    if not m:
        raise ValueError(f"{path}: no `module {module} #( ... ) ( ... );` header")
    params, ports, note = [], [], []
    for line in m.group(1).splitlines():
        s = line.strip()
        if s.startswith("//"):
            note.append(s.lstrip("/ ").strip())
        elif (p := _PARAM.match(line)):
            params.append(Param(p.group(1), p.group(2), " ".join(note)))
            note = []
        elif s:
            raise ValueError(f"{path}: cannot read parameter line {s!r}")
    for line in m.group(2).splitlines():
        s = line.strip()
        if not s or s.startswith(("//", "/*", "*")):
            continue
        p = _PORT.match(line)
        if not p:
            raise ValueError(f"{path}: cannot read port line {s!r}")
        ports.append(Port(p.group(4), "in" if p.group(1) == "input" else "out",
                          p.group(2).strip() if p.group(2) else None, p.group(3).strip() if p.group(3) else None))
    return params, ports


def _el(parent, tag: str, text: str | None = None, **attrs: str) -> ET.Element:
    e = ET.SubElement(parent, f"{{{NS}}}{tag}", attrs)
    if text is not None:
        e.text = text
    return e


def _bus_interface(parent, name: str, prefix: str, ports: list[Port], mode: str, lite: bool) -> None:
    bi = _el(parent, "busInterface")
    _el(bi, "name", name)
    _el(bi, "busType", vendor="xilinx.com", library="interface", name="aximm", version="1.0")
    ab = _el(_el(bi, "abstractionTypes"), "abstractionType")
    _el(ab, "abstractionRef", vendor="xilinx.com", library="interface", name="aximm_rtl", version="1.0")
    maps = _el(ab, "portMaps")
    for p in ports:
        if not p.name.startswith(prefix):
            continue
        pm = _el(maps, "portMap")
        _el(_el(pm, "logicalPort"), "name", p.name[len(prefix):].upper())
        _el(_el(pm, "physicalPort"), "name", p.name)
    if mode == "slave":
        _el(_el(bi, "slave"), "memoryMapRef", memoryMapRef="kmem_regs_mmap")
    else:
        _el(bi, "master")
    params = _el(bi, "parameters")
    par = _el(params, "parameter", parameterId=f"BUSIFPARAM_{name}_PROTOCOL", resolve="immediate")
    _el(par, "name", "PROTOCOL")
    _el(par, "value", "AXI4LITE" if lite else "AXI4")


def ipxact() -> str:
    from peakrdl_ipxact import IPXACTExporter

    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "kmem_top.xml"
        IPXACTExporter(vendor=VENDOR, library=LIBRARY, version=str(regmap.ip_revision())).export(
            regmap.rdl_root(), str(path), component_name="kmem_top")
        ET.register_namespace("ipxact", NS)
        ET.register_namespace("xsi", "http://www.w3.org/2001/XMLSchema-instance")
        tree = ET.parse(path)
    comp = tree.getroot()
    params, ports = top_interface()
    # IEEE 1685-2014 order: ... busInterfaces, ..., memoryMaps, model, ..., description, parameters
    mm = comp.find(f"{{{NS}}}memoryMaps")
    pos = list(comp).index(mm)
    bis = ET.Element(f"{{{NS}}}busInterfaces")
    _bus_interface(bis, "s_axil", "s_axil_", ports, "slave", lite=True)
    _bus_interface(bis, "m_axi", "m_axi_", ports, "master", lite=False)
    comp.insert(pos, bis)
    model = ET.Element(f"{{{NS}}}model")
    comp.insert(pos + 2, model)
    inst = _el(_el(model, "instantiations"), "componentInstantiation")
    _el(inst, "name", "verilog_rtl")
    _el(inst, "language", "Verilog")
    _el(inst, "moduleName", "kmem_top")
    mps = _el(inst, "moduleParameters")
    for p in params:
        mp = _el(mps, "moduleParameter", parameterId=f"MODEL_{p.name}", resolve="user", dataType="integer")
        _el(mp, "name", p.name)
        if p.desc:
            _el(mp, "description", p.desc)
        _el(mp, "value", p.name)  # the component parameter of the same name
    pe = _el(model, "ports")
    for p in ports:
        port = _el(pe, "port")
        _el(port, "name", p.name)
        wire = _el(port, "wire")
        _el(wire, "direction", p.direction)
        if p.left is not None:
            vec = _el(_el(wire, "vectors"), "vector")
            _el(vec, "left", p.left)
            _el(vec, "right", p.right)
    _el(comp, "description", "GAME KmEM IP: K-means and EM passes of a Gaussian-mixture map over a point cloud "
                             "in DDR (docs/registers.md, docs/numerics.md).")
    ps = _el(comp, "parameters")
    for p in params:
        par = _el(ps, "parameter", parameterId=p.name, resolve="user", type="longint")
        _el(par, "name", p.name)
        _el(par, "value", p.value)
    ET.indent(tree, space="  ")
    head = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n" \
           "<!-- From rtl/kmem_regs.rdl and rtl/kmem_top.v by game spec (its regs-write option; " \
           "PeakRDL-ipxact, then ports, parameters and bus interfaces): do not edit. -->\n"
    return head + ET.tostring(comp, encoding="unicode") + "\n"


def html(out_dir: Path) -> Path:
    """PeakRDL-html's browsable register documentation; returns its index.html."""
    from peakrdl_html import HTMLExporter

    out_dir = Path(out_dir)
    HTMLExporter().export(regmap.rdl_root(), str(out_dir))
    return out_dir / "index.html"


GENERATED = {"rtl/kmem_regs.vh": regmap.verilog_header, "sw/include/kmem_regs.h": c_header,
             "rtl/kmem_top.ipxact.xml": ipxact}


def write_all() -> list[Path]:
    """Rewrite every committed file generated from the RDL (the docs table is pasted: see regmap.markdown)."""
    out = []
    for rel, fn in GENERATED.items():
        path = REPO / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(fn())
        out.append(path)
    return out


def stale() -> list[str]:
    """The generated files that differ from what the RDL gives now."""
    return [rel for rel, fn in GENERATED.items() if not (REPO / rel).is_file() or (REPO / rel).read_text() != fn()]
