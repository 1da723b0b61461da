/*
 * GAME: the PS side of one pass, in C99 -- the reference a board port starts from.
 *
 * UpdateParam (statistics block -> new parameters, docs/numerics.md section 2) and the parameter
 * quantisation with the per-pass settings (parameter block codes, A_SHIFT, G_SHIFT's g fraction,
 * docs/numerics.md section 8). Bit for bit the same as pymodel (pymodel.core.update.update_params,
 * pymodel.core.fixed.stats_to_params and quantize_params with the spec's rules: g_rule "sigma1",
 * a_rule "smallest"); tests/test_sw_ps.py checks that on random and real statistics blocks.
 *
 * Numbers: float64 everywhere, IEEE 754 with round-to-nearest, no fused multiply-add (build with
 * -ffp-contract=off on targets that have FMA, e.g. AArch64) and no -ffast-math. Sums over components
 * use numpy's pairwise order (game_pairwise_sum), so that every rounding is numpy's.
 *
 * Units: grid units (the point grid of docs/numerics.md section 1); variances in grid units^2.
 * Arrays of three per component are row-major: a[3 * k + axis].
 */
#ifndef GAME_PS_H
#define GAME_PS_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* A fixed-point preset: the constants the PS step needs (sw/include/game_presets.h has them all). */
typedef struct {
    const char *name;
    int bw_mu;        /* mean bits (signed) */
    int sh_mu;        /* a mean code's LSB = 2^sh_mu grid units */
    int f_rstd;       /* RStd fraction: RStd = round(2^f_rstd / sigma) */
    int64_t rstd_max; /* RStd's largest code */
    int64_t w_max;    /* W's largest code */
    int bw_a;         /* amplitude A bits */
    int f_a;          /* A's fraction before the A shift */
    int sh_a_max;     /* the largest A shift that matters */
    int bw_phi;       /* one phi factor's bits */
    int bw_big_phi;   /* Phi = phi0 phi1 phi2 bits */
    int f_big_phi;    /* Phi's fraction */
    int bw_g;         /* g bits (unsigned) */
    int f_g;          /* g's fraction when no live component gives a probe value */
    int64_t phi_1;    /* the phi table's entry at |u| = 1 (one standard deviation), 0 beyond the table */
    int64_t r_one;    /* responsibility code of one whole point */
    int sh_tau;       /* tau's pre-shift in the IP: tau counts 2^sh_tau */
} game_preset_t;

/* The parameter block of one pass and its settings (what the PS writes to DDR and the registers). */
typedef struct {
    int64_t *mu;     /* [3K] signed codes */
    int64_t *rstd;   /* [3K] in [1, rstd_max] */
    int64_t *w;      /* [K]  in [1, w_max] for live components, 0 for empty ones */
    int a_shift;     /* register A_SHIFT */
    int g_frac;      /* g's fractional length; G_SHIFT = f_a - min(a_shift, sh_a_max) + f_big_phi - g_frac */
} game_block_t;

/* Return codes */
#define GAME_OK 0
#define GAME_EARG (-1) /* NULL pointer, or K outside 1..GAME_PS_K_LIMIT */

/* The largest K these functions take (the IP's K_MAX is at most 511: CONFIG0.K_MAX has 9 bits) */
#define GAME_PS_K_LIMIT 1024

/* numpy's pairwise summation of n doubles (numpy/_core/src/umath/loops_utils.h.src), so that a sum
 * over components rounds as numpy.sum does. */
double game_pairwise_sum(const double *a, size_t n);

/*
 * UpdateParam: eta [K], rho [3K], tau [3K] as the IP wrote them; prev_mu/prev_var [3K] the parameters
 * of the pass (an empty component keeps them); reg[3] scikit-learn's reg_covar and floor[3] the
 * variance floor, both in grid units^2. Writes pi [K], mu [3K], var [3K] and empty [K] (1 = fewer
 * than one point of responsibility: weight 0, previous mean and variance).
 */
int game_update_params(const game_preset_t *pr, int k, const int64_t *eta, const int64_t *rho, const int64_t *tau,
                       const double *prev_mu, const double *prev_var, const double reg[3], const double floor_var[3],
                       double *pi, double *mu, double *var, uint8_t *empty);

/*
 * The parameter block of the next pass from parameters in grid units: mean codes, RStd, W (empty
 * components W = 0), A_SHIFT (the smallest that saturates no live A) and g's fraction (Eq. 10 over
 * the g each live component gives a point one sigma away on every axis). KM_SHIFT is the grid's and
 * goes to its register unchanged. For a K-means pass call it with pi = 1/K and var = 1.
 */
int game_quantize_params(const game_preset_t *pr, int k, const double *pi, const double *mu, const double *var,
                         const uint8_t *empty, game_block_t *out);

#ifdef __cplusplus
}
#endif

#endif /* GAME_PS_H */
