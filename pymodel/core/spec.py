"""The numeric specification, read from ``spec.json`` (the one source of truth).

:func:`preset` returns a :class:`Preset` whose fields are the primary widths of
Table I plus every derived shift, width and layout size the model, the PS and the
RTL use. docs/numerics.md explains each; ``game spec --markdown`` prints the table
that the doc embeds and a test checks that the two agree.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from functools import lru_cache
from importlib import resources

import numpy as np

from .errors import InputError


@lru_cache(maxsize=1)
def raw() -> dict:
    with resources.files("pymodel.core").joinpath("spec.json").open("r", encoding="utf-8") as f:
        return json.load(f)


def k_max() -> int:
    return int(raw()["limits"]["k_max"])


def n_max() -> int:
    return 1 << int(raw()["limits"]["log2_n_max"])


def axis_shift_max() -> int:
    """Largest difference between the fractional lengths of two axes of the point grid (KM_SHIFT's range)."""
    return int(raw()["limits"]["axis_shift_max"])


def preset_names() -> list[str]:
    return list(raw()["presets"])


def fixed_preset_names() -> list[str]:
    return [n for n, p in raw()["presets"].items() if not p["float"]]


@dataclass(frozen=True)
class Preset:
    """All widths (bw_*), fractional lengths (f_*) and shifts (sh_*) of one preset."""

    name: str
    paper: str
    is_float: bool
    # primary widths (Table I)
    bw_z: int = 0
    bw_pi: int = 0
    bw_mu: int = 0
    bw_rstd: int = 0
    bw_g: int = 0
    bw_r: int = 0
    f_g: int = 0
    # common widths
    bw_u: int = 16
    f_u: int = 11
    bw_phi: int = 16
    f_phi: int = 17
    lut_index_frac: int = 6
    lut_size: int = 512
    bw_Phi: int = 16
    f_Phi: int = 19
    bw_l: int = 11
    bw_A: int = 32
    bw_s: int = 24
    bw_recip: int = 16
    bw_stat: int = 64
    log2_n_max: int = 20
    k_max: int = 128
    axis_shift_max: int = 3
    # derived
    sh_mu: int = 0
    f_rstd: int = 0
    sh_u: int = 0
    sh_lut: int = 0
    sh_A_max: int = 0
    f_A: int = 0
    sh_g: int = 0
    sh_g_max: int = 0
    r_one: int = 0
    w_max: int = 0
    rstd_max: int = 0
    g_max: int = 0
    u_max: int = 0
    bw_d: int = 0
    bw_dist: int = 0
    acc_eta: int = 0
    acc_rho: int = 0
    acc_tau: int = 0
    sh_tau: int = 0
    point_elem_bytes: int = 0
    param_elem_bytes: int = 0
    extra: dict = field(default_factory=dict, compare=False, hash=False)

    # sizes of the DDR blocks -------------------------------------------------
    @property
    def point_bytes(self) -> int:
        return 4 * self.point_elem_bytes

    @property
    def param_bytes(self) -> int:
        return 8 * self.param_elem_bytes

    stat_record_bytes = 64

    def stats_block_bytes(self, k: int) -> int:
        return (k + 1) * self.stat_record_bytes

    @property
    def bw_v(self) -> int:
        """CalProb's output word per component: EM {L, g}, K-means D."""
        return max(self.bw_g + self.bw_l, self.bw_dist)

    @property
    def l_dead(self) -> int:
        """The far word of a component with w = 0: larger than any live component's L."""
        return (1 << self.bw_l) - 1

    @property
    def sigma_min(self) -> float:
        """The smallest sigma the parameter block can express, in grid units: RStd's largest code.
        UpdateParam never lets a variance fall below its square (docs/numerics.md section 8)."""
        return 2.0**self.f_rstd / self.rstd_max

    def as_dict(self) -> dict:
        d = asdict(self)
        d.pop("extra")
        return d


def _derive(name: str, p: dict, f_rstd: int | None = None) -> Preset:
    lim = raw()["limits"]
    com = raw()["common"]
    if p["float"]:
        return Preset(name=name, paper=p["paper"], is_float=True)
    bw_z, bw_pi, bw_mu, bw_rstd, bw_g, bw_r = (p[k] for k in ("z", "pi", "mu", "rstd", "g", "r"))
    if bw_mu > bw_z:
        raise ValueError(f"{name}: mean width {bw_mu} > point width {bw_z} is not supported")
    L = int(lim["log2_n_max"])
    f_u = com["u"]["frac"]
    f_phi = com["phi"]["frac"]
    f_Phi = com["Phi"]["frac"]
    if f_Phi != 3 * f_phi - 2 * com["phi"]["bw"]:
        raise ValueError("Phi.frac must equal 3*phi.frac - 2*phi.bw (two products, each >> phi.bw)")
    lut_frac = com["phi_lut"]["index_frac"]
    lut_size = com["phi_lut"]["size"]
    # RStd is 1/sigma in 1/(grid unit). With as many RStd bits as z bits, code 1 means sigma = half the
    # grid (2^(bw_z-1) units), the broadest component that means anything, and the largest code
    # sigma_min = 2^f_rstd / rstd_max is half a unit. An RStd with fewer bits than z cannot span that
    # range; it gives up one octave at the broad end (code 1: a quarter of the grid) for one at the
    # thin end (sigma_min = 64.3 units for an 8-bit RStd on a 16-bit grid), measured best by
    # `game calibrate --rstd` (docs/numerics.md section 2).
    if f_rstd is None:
        f_rstd = bw_z - 1 if bw_rstd >= bw_z else bw_z - 2
    f_rstd = int(f_rstd)
    bw_A = com["A"]["bw"]
    # A = W R0 R1 R2 >> A_SHIFT (a run-time register); sh_A_max never saturates, larger shifts are clamped
    sh_A_max = max(0, bw_pi + 3 * bw_rstd - bw_A)
    f_A = bw_pi + 3 * f_rstd  # A's fraction at A_SHIFT = 0; A_SHIFT = a gives f_A - a
    f_g = int(p["g_frac"])
    sh_g = f_A - sh_A_max + f_Phi - f_g  # reset value, at A_SHIFT = sh_A_max
    s_max = int(lim["axis_shift_max"])
    acc_tau_full = bw_r + 2 * bw_z - 2 + L  # unsigned bits of sum r*z^2
    stat_bw = com["stat"]["bw"]
    sh_tau = max(0, acc_tau_full - (stat_bw - 1))
    pr = Preset(
        name=name,
        paper=p["paper"],
        is_float=False,
        bw_z=bw_z,
        bw_pi=bw_pi,
        bw_mu=bw_mu,
        bw_rstd=bw_rstd,
        bw_g=bw_g,
        bw_r=bw_r,
        f_g=f_g,
        bw_u=com["u"]["bw"],
        f_u=f_u,
        bw_phi=com["phi"]["bw"],
        f_phi=f_phi,
        lut_index_frac=lut_frac,
        lut_size=lut_size,
        bw_Phi=com["Phi"]["bw"],
        f_Phi=f_Phi,
        bw_l=com["far"]["bw"],
        bw_A=bw_A,
        bw_s=com["s"]["bw"],
        bw_recip=com["recip"]["bw"],
        bw_stat=stat_bw,
        log2_n_max=L,
        k_max=int(lim["k_max"]),
        axis_shift_max=s_max,
        sh_mu=bw_z - bw_mu,
        f_rstd=f_rstd,
        sh_u=f_rstd - f_u,
        sh_lut=f_u - lut_frac,
        sh_A_max=sh_A_max,
        f_A=f_A,
        sh_g=sh_g,
        sh_g_max=bw_A + com["Phi"]["bw"] - 1,
        r_one=(1 << bw_r) - 1,
        w_max=(1 << bw_pi) - 1,
        rstd_max=(1 << bw_rstd) - 1,
        g_max=(1 << bw_g) - 1,
        u_max=(1 << (com["u"]["bw"] - 1)) - 1,
        bw_d=bw_z + 1,
        bw_dist=2 * (bw_z + 1) + 2 + 2 * s_max,  # three d^2 terms, each scaled by up to 4^s_max
        acc_eta=bw_r + L,
        acc_rho=bw_r + bw_z + L,
        acc_tau=acc_tau_full - sh_tau,
        sh_tau=sh_tau,
        point_elem_bytes=1 if bw_z <= 8 else 2,
        param_elem_bytes=1 if max(bw_mu, bw_rstd, bw_pi) <= 8 else 2,
    )
    _check(pr)
    return pr


def _check(p: Preset) -> None:
    """Static proofs the spec relies on; a spec edit that breaks one fails loudly."""
    if p.bw_s < p.bw_g + math.ceil(math.log2(p.k_max)):
        raise ValueError(f"{p.name}: s ({p.bw_s} bits) can overflow summing {p.k_max} g's of {p.bw_g} bits")
    if p.bw_r > p.bw_recip:
        raise ValueError(f"{p.name}: r wider than the reciprocal")
    if p.lut_size << p.sh_lut > p.u_max + 1:
        raise ValueError(f"{p.name}: phi LUT covers more than the |u| range")
    if not 0 <= p.sh_g <= p.sh_g_max:
        raise ValueError(f"{p.name}: g_frac {p.f_g} gives a reset G_SHIFT {p.sh_g} outside 0..{p.sh_g_max}")
    if not 0 <= p.axis_shift_max <= 3:
        raise ValueError(f"{p.name}: axis_shift_max must be 0..3 (KM_SHIFT fields are 2 bits)")
    if max(p.acc_eta, p.acc_rho, p.acc_tau) > p.bw_stat - 1:
        raise ValueError(f"{p.name}: an accumulator does not fit a signed {p.bw_stat}-bit word")
    # the far word: three clamped indices sum below the dead marker, and AllocateResp's tree key holds it
    if 3 * (p.lut_size - 1) >= (1 << p.bw_l) - 1 or p.bw_l > p.bw_dist:
        raise ValueError(f"{p.name}: the far word L does not fit {p.bw_l} bits or AllocateResp's key")
    # products the model forms in int64 (and the RTL in DSPs)
    if p.bw_A + p.bw_Phi > 63 or p.bw_d + p.bw_rstd > 63:
        raise ValueError(f"{p.name}: an intermediate product exceeds 63 bits")


@lru_cache(maxsize=None)
def preset(name: str | None = None) -> Preset:
    name = (name or raw()["default_preset"]).lower()
    presets = raw()["presets"]
    if name not in presets:
        raise InputError(f"unknown preset {name!r}; choose one of {', '.join(presets)}")
    return _derive(name, presets[name])


def preset_variant(name: str, f_rstd: int) -> Preset:
    """A preset with another RStd fraction, everything that depends on it re-derived and checked:
    for the design study of ``game calibrate --rstd`` only (the RTL is built from spec.json's)."""
    name = name.lower()
    try:
        return _derive(name, raw()["presets"][name], f_rstd=f_rstd)
    except ValueError as exc:  # a fraction whose derived formats do not fit: the user's value
        raise InputError(f"f_rstd {f_rstd} for {name}: {exc}") from None


@lru_cache(maxsize=None)
def phi_lut(name: str | None = None) -> np.ndarray:
    """phi LUT contents: PHI[i] = min(round(phi((i + 0.5) * 2^-index_frac) * 2^f_phi), 2^bw_phi - 1).

    Entry i covers |u| in [i, i+1) * 2^-index_frac (the index truncates), so the
    table holds phi at bin centres. Indices >= size read 0.
    """
    p = preset(name)
    i = np.arange(p.lut_size, dtype=np.float64)
    u = (i + 0.5) * 2.0 ** (-p.lut_index_frac)
    phi = np.exp(-0.5 * u * u) / math.sqrt(2.0 * math.pi)
    v = np.floor(phi * 2.0**p.f_phi + 0.5)
    return np.minimum(v, (1 << p.bw_phi) - 1).astype(np.int64)


# ------------------------------------------------------------------ generators
_TABLE_ROWS = [
    ("bw_z", "z (point coordinate), signed"),
    ("bw_mu", "mu (mean), signed"),
    ("sh_mu", "mu LSB = 2^sh_mu grid units"),
    ("bw_rstd", "RStd = 1/sigma, unsigned"),
    ("f_rstd", "RStd fraction (1/grid unit)"),
    ("bw_pi", "W (weight, pi / max pi), unsigned"),
    ("bw_u", "u, magnitude only (bw_u-1 bits used)"),
    ("f_u", "u fraction"),
    ("sh_u", "u = round(abs(d)*RStd >> sh_u); negative: shift left"),
    ("bw_phi", "phi(u), unsigned"),
    ("f_phi", "phi fraction"),
    ("f_Phi", "Phi = phi0*phi1*phi2 fraction"),
    ("sh_A_max", "A = sat(round(W*R0*R1*R2 >> min(A_SHIFT, sh_A_max)), 32)"),
    ("f_A", "A fraction at A_SHIFT = 0 (A_SHIFT = a: f_A - a)"),
    ("bw_g", "g, unsigned"),
    ("f_g", "g fraction (reset value; Eq. 10 by calibration)"),
    ("sh_g", "g = round(A*Phi >> sh_g): reset value (at A_SHIFT = sh_A_max); the PS sets it per pass"),
    ("sh_g_max", "largest legal sh_g (G_SHIFT register range 0..sh_g_max)"),
    ("bw_s", "s = sum g, unsigned"),
    ("bw_r", "r, unsigned (fraction bw_r)"),
    ("r_one", "r code for 1 (K-means one-hot, EM saturation)"),
    ("bw_dist", "K-means squared distance (per-axis scaled), unsigned"),
    ("acc_eta", "eta accumulator bits (N <= 2^20)"),
    ("acc_rho", "rho accumulator bits, signed"),
    ("acc_tau", "tau accumulator bits"),
    ("sh_tau", "tau term pre-shift (r*z^2 >> sh_tau)"),
    ("point_bytes", "bytes per point record"),
    ("param_bytes", "bytes per parameter record"),
]


def markdown_table() -> str:
    names = fixed_preset_names()
    ps = [preset(n) for n in names]
    lines = ["| quantity | " + " | ".join(names) + " |", "|---|" + "---:|" * len(names)]
    for attr, label in _TABLE_ROWS:
        vals = [str(getattr(p, attr)) for p in ps]
        lines.append(f"| `{attr}`: {label} | " + " | ".join(vals) + " |")
    return "\n".join(lines)


def verilog_header(name: str | None = None) -> str:
    """Verilog localparams for one preset (include inside a module)."""
    p = preset(name)
    if p.is_float:
        raise ValueError("the float preset has no RTL")
    keys = [
        "bw_z", "bw_pi", "bw_mu", "bw_rstd", "bw_g", "bw_r", "bw_u", "f_u", "bw_phi", "bw_Phi",
        "bw_A", "bw_s", "bw_recip", "bw_l", "sh_mu", "f_rstd", "sh_u", "sh_lut", "sh_A_max", "sh_g",
        "sh_g_max", "r_one",
        "bw_d", "bw_dist", "acc_eta", "acc_rho", "acc_tau", "sh_tau", "lut_size", "log2_n_max", "k_max",
        "axis_shift_max",
    ]
    out = [f"// Generated by `game spec --verilog {p.name}` from pymodel/core/spec.json: do not edit.",
           f"// Preset {p.name}: {p.paper}"]
    for k in keys:
        out.append(f"localparam integer {k.upper()} = {getattr(p, k)};")
    return "\n".join(out) + "\n"


def phi_lut_hex(name: str | None = None) -> str:
    """$readmemh image of the phi LUT."""
    p = preset(name)
    digits = (p.bw_phi + 3) // 4
    return "\n".join(f"{int(v):0{digits}x}" for v in phi_lut(name)) + "\n"


def phi_lut_verilog(name: str | None = None) -> str:
    """rtl/phi_lut.vh: the phi table as a ROM image, to `include in the body of rtl/phi_rom.v and
    rtl/phi_rom_lut.v after their declaration of the array ``phi_mem`` (whose attribute asks for
    block RAM or for logic).

    It declares PHI_SIZE, PHI_BW and PHI_AW and initialises every entry of ``phi_mem``.
    The RTL clamps an index beyond the table to its last entry, so that entry must read 0, as the
    model's indices >= size do (checked here)."""
    p = preset(name)
    lut = phi_lut(name)
    if lut[-1] != 0:
        raise ValueError("phi LUT: the last entry must be 0 (the RTL clamps larger indices to it)")
    iw = max(1, (p.lut_size - 1).bit_length())
    out = ["// Generated by `game spec --phi-vh` from pymodel/core/spec.json: do not edit.",
           f"// PHI[i] = min(round(phi((i + 0.5) * 2^-{p.lut_index_frac}) * 2^{p.f_phi}), 2^{p.bw_phi} - 1),"
           f" i = 0..{p.lut_size - 1} (docs/numerics.md section 3)",
           f"localparam integer PHI_SIZE = {p.lut_size};",
           f"localparam integer PHI_BW = {p.bw_phi};",
           f"localparam integer PHI_AW = {iw};",
           "",
           "// phi_mem [0:PHI_SIZE-1], PHI_BW bits a word: declared by the including module",
           "initial begin"]
    for i, v in enumerate(lut):
        out.append(f"    phi_mem[{i}] = {p.bw_phi}'d{int(v)};")
    out += ["end", ""]
    return "\n".join(out)


# ------------------------------------------------------------------ RTL parameter sets
# Verilog parameter -> Preset field; one table for every module, the testbenches and make synth
_RTL_PARAM = {
    "BW_Z": "bw_z", "BW_MU": "bw_mu", "BW_RSTD": "bw_rstd", "BW_PI": "bw_pi", "BW_G": "bw_g",
    "BW_DIST": "bw_dist", "BW_L": "bw_l", "BW_R": "bw_r", "BW_S": "bw_s", "SH_MU": "sh_mu", "SH_U": "sh_u",
    "SH_LUT": "sh_lut", "SH_A_MAX": "sh_A_max", "SH_TAU": "sh_tau", "ACC_ETA": "acc_eta", "ACC_RHO": "acc_rho",
    "ACC_TAU": "acc_tau",
}
RTL_MODULE_PARAMS = {
    "calprob": ["BW_Z", "BW_MU", "BW_RSTD", "BW_PI", "BW_G", "BW_DIST", "BW_L", "SH_MU", "SH_U", "SH_LUT",
                "SH_A_MAX"],
    # the PE as calprob instantiates it (its other parameters are calprob's constants, the PE's defaults)
    "calprob_pe": ["BW_Z", "BW_MU", "BW_RSTD", "BW_G", "BW_DIST", "BW_L", "SH_MU", "SH_U", "SH_LUT"],
    "allocate_resp": ["BW_G", "BW_DIST", "BW_L", "BW_R", "BW_S"],
    "collect_stat": ["BW_Z", "BW_R", "SH_TAU", "ACC_ETA", "ACC_RHO", "ACC_TAU", "CNT_WIDTH"],
    "kmem_core": ["BW_Z", "BW_MU", "BW_RSTD", "BW_PI", "BW_G", "BW_DIST", "BW_L", "BW_R", "BW_S", "SH_MU", "SH_U",
                  "SH_LUT", "SH_A_MAX", "SH_TAU", "ACC_ETA", "ACC_RHO", "ACC_TAU", "CNT_WIDTH"],
    "kmem_top": ["BW_Z", "BW_MU", "BW_RSTD", "BW_PI", "BW_G", "BW_DIST", "BW_L", "BW_R", "BW_S", "SH_MU", "SH_U",
                 "SH_LUT", "SH_A_MAX", "SH_TAU", "ACC_ETA", "ACC_RHO", "ACC_TAU", "LOG2_N_MAX"],
    "point_unpack": ["BW_Z", "EB", "N_WIDTH"],
    "param_load": ["BW_MU", "BW_RSTD", "BW_PI", "EB"],
}
# parameters that are not a Preset field: name -> function of (module, preset)
_RTL_DERIVED = {
    "CNT_WIDTH": lambda m, p: p.log2_n_max + 1,
    "N_WIDTH": lambda m, p: p.log2_n_max + 1,
    "LOG2_N_MAX": lambda m, p: p.log2_n_max,
    "EB": lambda m, p: p.point_elem_bytes if m == "point_unpack" else p.param_elem_bytes,
}


def rtl_parameters(module: str, preset_name: str, k_max: int) -> dict:
    """The Verilog parameters of ``module`` for a preset and K_MAX, derived from spec.json."""
    p = preset(preset_name)
    out = {} if module in ("point_unpack", "calprob_pe") else {"K_MAX": k_max}
    for name in RTL_MODULE_PARAMS[module]:
        out[name] = _RTL_DERIVED[name](module, p) if name in _RTL_DERIVED else getattr(p, _RTL_PARAM[name])
    return out


# ------------------------------------------------------------------ RTL timing (rtl/kmem_core.v, docs/registers.md)
CALPROB_LATENCY = 18  # rtl/calprob.v
RECIP_LATENCY = 18  # rtl/recip_unit.v: 2 normalisation stages + 16 division stages


def allocate_resp_latency(k_max: int) -> int:
    """rtl/allocate_resp.v: input register, clog2(K_MAX) tree levels, the reciprocal, 5 output stages."""
    return 1 + (k_max - 1).bit_length() + RECIP_LATENCY + 5


def core_latency(k_max: int) -> int:
    """kmem_core's pipeline latency: CalProb 18 + AllocateResp clog2(K_MAX) + 24."""
    return CALPROB_LATENCY + allocate_resp_latency(k_max)


# rtl/collect_stat.v: edges from taking a pass's last point to its first statistics word presented
# (the accumulation pipeline drains, then the readout starts)
COLLECT_STAT_READOUT_START = 7


# kmem_top's cycles per pass beyond the points, the components and the core (docs/registers.md): the trailer
# record, the fixed hand-offs around the core (tb/kmem_top's throughput test measures N + 9K + LATENCY +
# TRAILER + HANDOFF at full memory rate) and the slack the bound keeps for the memory model's latency
PASS_TRAILER_CYCLES = 8
PASS_HANDOFF_CYCLES = 35
PASS_SLACK_CYCLES = 3


def pass_cycle_bound(n: int, k: int, k_max: int) -> int:
    """kmem_top, memory at full rate: a pass takes at most N + 9 K + LATENCY + 46 cycles (46 = trailer 8 +
    hand-offs 35 + slack 3)."""
    return n + 9 * k + core_latency(k_max) + PASS_TRAILER_CYCLES + PASS_HANDOFF_CYCLES + PASS_SLACK_CYCLES
