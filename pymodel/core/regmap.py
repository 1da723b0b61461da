"""The AXI-Lite register map of kmem_top, read from its one source, ``rtl/kmem_regs.rdl`` (SystemRDL 2.0).

The RDL file is compiled with systemrdl-compiler (the reference SystemRDL front end) and turned into
the small tables here. From them: the RTL's header ``rtl/kmem_regs.vh`` (:func:`verilog_header`,
``game spec --regs-vh``), the table in docs/registers.md (:func:`markdown`), and the PS driver
(``tb/kmem_ps.py`` and the co-simulation look registers up by name through :func:`offset`,
:func:`field`, :func:`bit`). The PeakRDL outputs (the C header, IP-XACT, HTML) are written by
``pymodel.hw.regsgen`` from the same compiled model. tests/test_regmap.py fails when a generated
file is stale; tb/kmem_regs checks the RTL's decode register by register against this model.

Conventions of the RDL file: a register without fields of its own holds one 32-bit field ``VALUE``
(here: ``fields == ()``, the register's reset and access are that field's). A field's ``access`` is
``ro`` (sw = r), ``wo`` (sw = w: reads 0), ``rw``, or ``w1c`` (sw = rw, onwrite = woclr).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from . import spec

RDL = Path(__file__).resolve().parents[2] / "rtl" / "kmem_regs.rdl"
WHOLE = "VALUE"  # the field name of a register without fields of its own
ADDR_WIDTH_UDP = "game_axil_addr_width"


@dataclass(frozen=True)
class Field:
    name: str
    lsb: int
    width: int
    access: str
    desc: str
    reset: int | None = None  # None: driven by the IP (a build parameter, a status bit, a counter)

    @property
    def mask(self) -> int:
        return ((1 << self.width) - 1) << self.lsb


@dataclass(frozen=True)
class Register:
    name: str
    offset: int
    access: str
    desc: str
    fields: tuple[Field, ...]
    reset: int | None = None  # the whole word after reset, None where a field has no reset
    write_mask: int = 0  # bits that read back what software wrote (rw fields)

    @property
    def writable(self) -> bool:
        """Software may write it (an AXI-Lite write answers OKAY while idle)."""
        return self.access != "ro"


def _access(node) -> str:
    from systemrdl.rdltypes import AccessType, OnWriteType

    sw = node.get_property("sw")
    if sw == AccessType.r:
        return "ro"
    if sw == AccessType.w:
        return "wo"
    if sw == AccessType.rw and node.get_property("onwrite") == OnWriteType.woclr:
        return "w1c"
    if sw == AccessType.rw and node.get_property("onwrite") is None:
        return "rw"
    raise ValueError(f"{node.get_path()}: access sw={sw} onwrite={node.get_property('onwrite')} is not one kmem_regs "
                     "implements (ro, wo, rw, w1c)")


@lru_cache(maxsize=1)
def rdl_root():
    """The elaborated SystemRDL model of the RDL file (systemrdl-compiler's RootNode), compiled once;
    pymodel.hw.regsgen hands it to the PeakRDL exporters."""
    from systemrdl import RDLCompileError, RDLCompiler

    rdlc = RDLCompiler()
    try:
        rdlc.compile_file(str(RDL))
        return rdlc.elaborate()
    except RDLCompileError as e:
        raise ValueError(f"{RDL}: SystemRDL compile error (messages above)") from e


@lru_cache(maxsize=1)
def _compiled():
    """(addr_width, tuple of Register) from the RDL file."""
    top = rdl_root().top
    regs = []
    for r in top.registers():
        fields = tuple(Field(f.inst_name, f.lsb, f.width, _access(f), f.get_property("desc") or "",
                             f.get_property("reset")) for f in r.fields())
        resets = [f.reset for f in fields]
        word = None if any(v is None for v in resets) else sum(v << f.lsb for v, f in zip(resets, fields, strict=True))
        wmask = sum(f.mask for f in fields if f.access == "rw")
        kinds = {f.access for f in fields}
        access = "ro" if kinds == {"ro"} else "rw"
        if len(fields) == 1 and fields[0].name == WHOLE:
            if fields[0].width != 32:
                raise ValueError(f"{r.inst_name}.{WHOLE} must span the 32-bit register")
            access, fields = fields[0].access, ()
        regs.append(Register(r.inst_name, int(r.address_offset), access, r.get_property("desc") or "", fields,
                             word, wmask))
    aw = top.get_property(ADDR_WIDTH_UDP)
    if aw is None:
        raise ValueError(f"{RDL}: the addrmap must set {ADDR_WIDTH_UDP}")
    _check(regs, int(aw))
    return int(aw), tuple(regs)


def registers() -> tuple[Register, ...]:
    return _compiled()[1]


def _check(regs: list[Register], aw: int | None = None) -> None:
    offs = [r.offset for r in regs]
    if len(set(offs)) != len(offs) or any(o % 4 for o in offs):
        raise ValueError("register offsets must be unique and 32-bit aligned")
    if aw is not None and max(offs) >= 1 << aw:
        raise ValueError("register offset beyond the AXI-Lite address width")
    for r in regs:
        used = 0
        for f in r.fields:
            if f.lsb + f.width > 32 or used & f.mask:
                raise ValueError(f"{r.name}.{f.name}: field overlaps or exceeds 32 bits")
            used |= f.mask


def addr_width() -> int:
    return _compiled()[0]


def _constant(reg: str, name: str | None = None) -> int:
    r = register(reg)
    v = r.reset if name is None else field(reg, name).reset
    if v is None:
        raise ValueError(f"{RDL}: {reg}{'.' + name if name else ''} needs a reset value (a constant)")
    return int(v)


def id_value() -> int:
    return _constant("ID")


def ip_revision() -> int:
    return _constant("VERSION", "REV")


def spec_version() -> int:
    """VERSION.SPEC: the RDL's constant, which must equal spec.json's version (bump both together)."""
    v = _constant("VERSION", "SPEC")
    if v != int(spec.raw()["version"]):
        raise ValueError(f"{RDL}: VERSION.SPEC resets to {v} but spec.json is version {spec.raw()['version']}")
    return v


def register(name: str) -> Register:
    for r in registers():
        if r.name == name:
            return r
    raise KeyError(name)


def offset(name: str) -> int:
    return register(name).offset


def field(reg: str, name: str) -> Field:
    for f in register(reg).fields:
        if f.name == name:
            return f
    raise KeyError(f"{reg}.{name}")


def bit(reg: str, name: str) -> int:
    """Mask of a field (for one-bit flags: the flag's bit)."""
    return field(reg, name).mask


def get(reg: str, name: str, value: int) -> int:
    f = field(reg, name)
    return (value >> f.lsb) & ((1 << f.width) - 1)


def verilog_header() -> str:
    """rtl/kmem_regs.vh: offsets and field positions as localparams (include inside a module)."""
    out = ["// Generated by `game spec --regs-vh` from rtl/kmem_regs.rdl: do not edit.",
           "// Register map of kmem_top; docs/registers.md describes it."]
    w = addr_width()
    out.append(f"localparam integer REGS_ADDR_WIDTH = {w};")
    out.append(f"localparam [31:0] REGS_ID_VALUE = 32'h{id_value():08x};")
    out.append(f"localparam [7:0] REGS_IP_REVISION = 8'd{ip_revision()};")
    out.append(f"localparam [7:0] REGS_SPEC_VERSION = 8'd{spec_version()};")
    for r in registers():
        out.append(f"localparam [{w - 1}:0] REG_{r.name} = {w}'h{r.offset:02x};")
        for f in r.fields:
            out.append(f"localparam integer {r.name}_{f.name} = {f.lsb};")
            if f.width > 1:
                out.append(f"localparam integer {r.name}_{f.name}_W = {f.width};")
    return "\n".join(out) + "\n"


def _reset_text(v: int | None, width: int) -> str:
    if v is None:
        return "IP"
    return f"0x{v:0{max(1, (width + 3) // 4)}X}" if width > 4 else str(v)


def markdown() -> str:
    """The register table embedded in docs/registers.md (reset "IP": the value comes from the IP)."""
    lines = ["| offset | register | access | bits | field | access | reset | meaning |",
             "|---:|---|---|---:|---|---|---:|---|"]
    for r in registers():
        rst = _reset_text(r.reset, 32) if not r.fields else ""
        lines.append(f"| 0x{r.offset:02X} | **{r.name}** | {r.access} | | | | {rst} | {r.desc} |")
        for f in r.fields:
            bits = f"{f.lsb}" if f.width == 1 else f"{f.lsb + f.width - 1}:{f.lsb}"
            lines.append(f"| | | | {bits} | {f.name} | {f.access} | {_reset_text(f.reset, f.width)} | {f.desc} |")
    return "\n".join(lines)
