"""The register map: one source (rtl/kmem_regs.rdl) for rtl/kmem_regs.vh, the C header, IP-XACT, docs/registers.md
and the PS driver. The RTL's decode against the same map is tb/kmem_regs (test_every_register_of_the_map)."""

from __future__ import annotations

import shutil
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from pymodel.core import regmap, spec
from pymodel.hw import regsgen

ROOT = Path(__file__).resolve().parent.parent


def test_committed_header_is_current():
    assert (ROOT / "rtl" / "kmem_regs.vh").read_text() == regmap.verilog_header(), \
        "rtl/kmem_regs.vh is stale: game spec --regs-write"


def test_generated_files_are_current():
    assert regsgen.stale() == [], "generated from rtl/kmem_regs.rdl and stale: run game spec --regs-write"


def test_spec_version_is_the_rdl_constant():
    assert regmap.spec_version() == spec.raw()["version"]
    assert regmap.id_value() == int.from_bytes(b"GAME", "big")


@pytest.mark.skipif(shutil.which("gcc") is None, reason="no C compiler")
def test_c_header_compiles_and_matches_the_map(tmp_path):
    """The PeakRDL header compiles as C11 (its static_assert) and every register's struct offset and
    field mask, as the compiler sees them, equals the map's."""
    lines = ["#include <stdio.h>", "#include <stddef.h>", '#include "kmem_regs.h"', "int main(void) {"]
    for r in regmap.registers():
        lines.append(f'  printf("{r.name} %zu %zu\\n", offsetof(kmem_regs_t, {r.name}), '
                     f"(size_t)KMEM_REGS_{r.name}_OFFSET);")
        for f in r.fields:
            lines.append(f'  printf("{r.name}.{f.name} %lu\\n", (unsigned long)KMEM_REGS__{r.name}__{f.name}_bm);')
    lines += ["  return 0;", "}"]
    src = tmp_path / "t.c"
    src.write_text("\n".join(lines) + "\n")
    exe = tmp_path / "t"
    subprocess.run(["gcc", "-std=c11", "-Wall", "-Werror", "-I", str(ROOT / "sw" / "include"), str(src), "-o",
                    str(exe)], check=True)
    got = subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout.split("\n")
    want = []
    for r in regmap.registers():
        want.append(f"{r.name} {r.offset} {r.offset}")
        want += [f"{r.name}.{f.name} {f.mask}" for f in r.fields]
    assert got[:-1] == want


def test_ipxact_component():
    """The IP-XACT component parses, names kmem_top's every port and parameter, and its memory map
    holds every register at its offset."""
    ns = {"ipxact": regsgen.NS}
    comp = ET.parse(ROOT / "rtl" / "kmem_top.ipxact.xml").getroot()
    assert comp.findtext("ipxact:name", namespaces=ns) == "kmem_top"
    params, ports = regsgen.top_interface()
    assert {p.name for p in ports} >= {"clk", "rst", "irq", "s_axil_awaddr", "m_axi_rdata"}
    got_ports = [e.text for e in comp.findall("ipxact:model/ipxact:ports/ipxact:port/ipxact:name", ns)]
    assert got_ports == [p.name for p in ports]
    got_params = [e.text for e in comp.findall("ipxact:parameters/ipxact:parameter/ipxact:name", ns)]
    assert got_params == [p.name for p in params] and "K_MAX" in got_params
    regs = {e.findtext("ipxact:name", namespaces=ns): int(e.findtext("ipxact:addressOffset", namespaces=ns)[2:], 16)
            for e in comp.iter(f"{{{regsgen.NS}}}register")}
    assert regs == {r.name: r.offset for r in regmap.registers()}
    slave = [b for b in comp.iter(f"{{{regsgen.NS}}}busInterface") if b.find("ipxact:slave", ns) is not None]
    assert len(slave) == 1 and all(p.text.startswith("s_axil_") for p in slave[0].iter(f"{{{regsgen.NS}}}name")
                                   if p.text.islower() and p.text != "s_axil")


def test_top_interface_rejects_unknown_lines(tmp_path):
    v = tmp_path / "top.v"
    v.write_text("module kmem_top #\n(\n    parameter K_MAX = 4\n)\n(\n    inout wire x\n);\nendmodule\n")
    with pytest.raises(ValueError, match="port line"):
        regsgen.top_interface(v)


def test_docs_table_is_current():
    assert regmap.markdown() in (ROOT / "docs" / "registers.md").read_text(), \
        "docs/registers.md is stale: paste `game spec --regs-md` over its table"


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
