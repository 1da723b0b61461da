"""The paper's reference figures (GAME, its Tables I and III and the headline), typed once from the
paper in ../shared/seed: every comparison in the project reads them from here. Imports nothing."""

from __future__ import annotations

# the headline: N = 90K, K = 128, 250 MHz, 0.48 ms per pass, 10 K-means + 25 EM passes, 59 fps
HEADLINE = {"n": 90_000, "k": 128, "clock_mhz": 250.0, "ms_per_pass": 0.48, "km_iters": 10, "em_iters": 25,
            "fps": 59.0}

# Table I (K = 64, Stanford Bunny): registration error per preset, rotation (deg), translation (mm)
TABLE1 = {
    "exp1": (0.432, 0.526), "exp2": (0.434, 0.528), "exp3": (0.641, 0.67),
    "exp4": (0.453, 0.569), "exp5": (0.462, 0.587), "exp6": (0.61, 0.655),
}

# Table II (K = 128): GAME's resource usage on the ZCU102, per cent
TABLE2 = {"bram": 9.0, "dsp": 20.0, "ff": 8.0, "lut": 64.0}

# Table III (N = 90K, ms per iteration), K = 128: the other platforms' EM and K-means passes
TABLE3 = {"game_ms": 0.48, "1080ti_em_ms": 39.2, "1080ti_km_ms": 13.59, "tx2_em_ms": 273.7, "tx2_km_ms": 124.3}


def table3_note() -> str:
    t = TABLE3
    return (f"Paper, K = 128, one EM pass: 1080Ti {t['1080ti_em_ms']} ms, TX2 {t['tx2_em_ms']} ms "
            f"(GAME {t['game_ms']} ms).")
