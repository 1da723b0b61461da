/*
 * GAME: UpdateParam and the parameter quantisation of one pass, in C99 (game_ps.h says what and how).
 *
 * Each function follows its pymodel counterpart line by line, in the same order of float64
 * operations, so that the results are the same bits: update_params (pymodel/core/update.py),
 * quantize_params, choose_a_shift, choose_g_frac, g_probe_values (pymodel/core/fixed.py),
 * amplitude (pymodel/core/ip.py), choose_fl and quantize (pymodel/core/quant.py).
 */
#include "game_ps.h"

#include <math.h>

#define EMPTY_MASS 1.0 /* pymodel.core.update.EMPTY_MASS: less than one point of responsibility */
#define PW_BLOCKSIZE 128

static double pairwise(const double *a, size_t n)
{
    if (n < 8) {
        double res = -0.0;
        size_t i;
        for (i = 0; i < n; i++) {
            res += a[i];
        }
        return res;
    }
    if (n <= PW_BLOCKSIZE) {
        double r[8], res;
        size_t i;
        int j;
        for (j = 0; j < 8; j++) {
            r[j] = a[j];
        }
        for (i = 8; i < n - (n % 8); i += 8) {
            for (j = 0; j < 8; j++) {
                r[j] += a[i + j];
            }
        }
        res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
        for (; i < n; i++) {
            res += a[i];
        }
        return res;
    }
    {
        size_t n2 = n / 2;
        n2 -= n2 % 8;
        return pairwise(a, n2) + pairwise(a + n2, n - n2);
    }
}

double game_pairwise_sum(const double *a, size_t n)
{
    /* numpy's add.reduce starts from its identity, 0.0 */
    return 0.0 + pairwise(a, n);
}

/* ------------------------------------------------------------------ UpdateParam */
int game_update_params(const game_preset_t *pr, int k, const int64_t *eta, const int64_t *rho, const int64_t *tau,
                       const double *prev_mu, const double *prev_var, const double reg[3], const double floor_var[3],
                       double *pi, double *mu, double *var, uint8_t *empty)
{
    double unit, tau_scale, tot;
    size_t live = 0;
    int c, j;

    if (!pr || !eta || !rho || !tau || !prev_mu || !prev_var || !reg || !floor_var || !pi || !mu || !var || !empty ||
        k < 1 || k > GAME_PS_K_LIMIT) {
        return GAME_EARG;
    }
    unit = (double)pr->r_one;
    tau_scale = (double)((int64_t)1 << pr->sh_tau);
    for (c = 0; c < k; c++) {
        /* mass = eta / unit; empty = mass < EMPTY_MASS */
        const double mass = (double)eta[c] / unit;
        empty[c] = mass < EMPTY_MASS;
        for (j = 0; j < 3; j++) {
            mu[3 * c + j] = prev_mu[3 * c + j];
            var[3 * c + j] = prev_var[3 * c + j];
        }
        if (!empty[c]) {
            const double e = (double)eta[c];
            for (j = 0; j < 3; j++) {
                /* mu = rho / eta; var = max(max(tau / eta - mu^2, 0) + reg, floor), tau in IP units * 2^sh_tau */
                const double m = (double)rho[3 * c + j] / e;
                double v = ((double)tau[3 * c + j] * tau_scale) / e - m * m;
                v = (v > 0.0 ? v : 0.0) + reg[j];
                mu[3 * c + j] = m;
                var[3 * c + j] = v > floor_var[j] ? v : floor_var[j];
            }
        }
        /* pi holds the live masses in order until they are summed */
        pi[c] = mass;
    }
    /* tot = sum of the live masses, in numpy's pairwise order over the live ones (mass[live].sum()) */
    for (c = 0; c < k; c++) {
        if (!empty[c]) {
            pi[live++] = pi[c];
        }
    }
    tot = game_pairwise_sum(pi, live);
    /* pi = mass / tot over live components, 0 elsewhere: spread the compacted masses back */
    for (c = k - 1; c >= 0; c--) {
        if (!empty[c]) {
            const double m = pi[--live];
            pi[c] = tot > 0.0 ? m / tot : 0.0;
        } else {
            pi[c] = 0.0;
        }
    }
    return GAME_OK;
}

/* ------------------------------------------------------------------ quantisation */
/* floor(x + 0.5): the PS rounding rule (pymodel.core.quant.round_half_up) */
static double round_half_up(double x)
{
    return floor(x + 0.5);
}

static double clip(double x, double lo, double hi)
{
    return x < lo ? lo : (x > hi ? hi : x);
}

static int bit_length(uint64_t v)
{
    int n = 0;
    while (v) {
        n++;
        v >>= 1;
    }
    return n;
}

/* W * R0 * R1 * R2 exactly: at most (2^16 - 1)^4 < 2^64 for the widest preset */
static uint64_t amp_product(const game_block_t *b, int c)
{
    return (uint64_t)b->w[c] * (uint64_t)b->rstd[3 * c] * (uint64_t)b->rstd[3 * c + 1] * (uint64_t)b->rstd[3 * c + 2];
}

static int applied_a_shift(const game_preset_t *pr, int a_shift)
{
    return a_shift < pr->sh_a_max ? a_shift : pr->sh_a_max;
}

/* A_k = min(round(W R0 R1 R2 >> a), 2^bw_a - 1), a = min(A_SHIFT, sh_a_max) */
static uint64_t amplitude(const game_preset_t *pr, const game_block_t *b, int c)
{
    const int sh = applied_a_shift(pr, b->a_shift);
    const uint64_t amax = (pr->bw_a >= 64) ? UINT64_MAX : (((uint64_t)1 << pr->bw_a) - 1);
    const uint64_t half = sh > 0 ? (uint64_t)1 << (sh - 1) : 0;
    const uint64_t v = (amp_product(b, c) + half) >> sh;
    return v < amax ? v : amax;
}

/* Eq. 10 objective of one candidate fraction: sum |x - dequantize(quantize(x))|, pairwise order */
static double quant_error(const double *x, size_t n, int bw, int fl, double *scratch)
{
    const double hi = (double)(((int64_t)1 << bw) - 1);
    const double up = ldexp(1.0, fl), down = ldexp(1.0, -fl);
    size_t i;
    for (i = 0; i < n; i++) {
        const double q = clip(round_half_up(x[i] * up), 0.0, hi);
        scratch[i] = fabs(x[i] - q * down);
    }
    return game_pairwise_sum(scratch, n);
}

int game_quantize_params(const game_preset_t *pr, int k, const double *pi, const double *mu, const double *var,
                         const uint8_t *empty, game_block_t *out)
{
    double mu_lo, mu_hi, rstd_top, pmax = 0.0;
    int any_live = 0, c, j;

    if (!pr || !pi || !mu || !var || !empty || !out || !out->mu || !out->rstd || !out->w || k < 1 ||
        k > GAME_PS_K_LIMIT) {
        return GAME_EARG;
    }
    mu_lo = -ldexp(1.0, pr->bw_mu - 1);
    mu_hi = ldexp(1.0, pr->bw_mu - 1) - 1.0;
    rstd_top = ldexp(1.0, pr->f_rstd);
    for (c = 0; c < k; c++) {
        for (j = 0; j < 3; j++) {
            const int i = 3 * c + j;
            /* mu code = sat(round(mu / 2^sh_mu)) */
            out->mu[i] = (int64_t)clip(round_half_up(mu[i] / ldexp(1.0, pr->sh_mu)), mu_lo, mu_hi);
            /* RStd = sat(round(min(2^f_rstd / sigma, 2 rstd_max)), 1, rstd_max); sigma = 0 gives rstd_max */
            {
                const double sigma = sqrt(var[i] > 0.0 ? var[i] : 0.0);
                double rs = sigma > 0.0 ? rstd_top / sigma : HUGE_VAL;
                const double cap = 2.0 * (double)pr->rstd_max;
                rs = rs < cap ? rs : cap;
                out->rstd[i] = (int64_t)clip(round_half_up(rs), 1.0, (double)pr->rstd_max);
            }
        }
        if (!empty[c]) {
            pmax = (!any_live || pi[c] > pmax) ? pi[c] : pmax;
            any_live = 1;
        }
    }
    /* W = sat(round(pi / max pi * w_max), 1, w_max) for live components, 0 for empty ones */
    for (c = 0; c < k; c++) {
        out->w[c] = empty[c] ? 0
                             : (int64_t)clip(round_half_up(pi[c] / pmax * (double)pr->w_max), 1.0, (double)pr->w_max);
    }

    /* A_SHIFT: the smallest shift at which no live component's A saturates */
    {
        uint64_t top = 0;
        int sh = pr->sh_a_max;
        if (any_live) {
            for (c = 0; c < k; c++) {
                if (out->w[c] > 0 && amp_product(out, c) > top) {
                    top = amp_product(out, c);
                }
            }
            sh = bit_length(top) - pr->bw_a;
            sh = sh < pr->sh_a_max ? sh : pr->sh_a_max;
            sh = sh > 0 ? sh : 0;
        }
        out->a_shift = sh;
    }

    /* g's fraction (rule "sigma1"): Eq. 10 over the g of every live component at |u| = 1 on each axis,
       raised where needed so that none of those g rounds to 0 */
    {
        const int a_frac = pr->f_a - applied_a_shift(pr, out->a_shift);
        const int hi = a_frac + pr->f_big_phi, lo = hi - (pr->bw_a + pr->bw_big_phi - 1);
        const int64_t half = (int64_t)1 << (pr->bw_phi - 1);
        const int64_t p1 = (pr->phi_1 * pr->phi_1 + half) >> pr->bw_phi;
        const int64_t big = (p1 * pr->phi_1 + half) >> pr->bw_phi;
        const double scale = ldexp(1.0, -(a_frac + pr->f_big_phi));
        double vals[GAME_PS_K_LIMIT], scratch[GAME_PS_K_LIMIT];
        size_t n = 0;
        int fl, best = 0, have = 0;
        double best_err = HUGE_VAL;

        for (c = 0; c < k; c++) {
            const double v = (double)amplitude(pr, out, c) * (double)big * scale;
            if (out->w[c] > 0 && v > 0.0) {
                vals[n++] = v;
            }
        }
        if (n == 0) {
            out->g_frac = pr->f_g < lo ? lo : (pr->f_g > hi ? hi : pr->f_g);
            return GAME_OK;
        }
        for (fl = lo; fl <= hi; fl++) {
            const double err = quant_error(vals, n, pr->bw_g, fl, scratch);
            if (!have || err < best_err) {
                best = fl;
                best_err = err;
                have = 1;
            }
        }
        /* raised where needed so that no live component's probe g rounds to 0: with P = A * Phi(1,1,1),
           rnd(P, sh_g) >= 1 exactly when sh_g <= bit_length(P) */
        if (big > 0) {
            uint64_t least = 0;
            int cover;
            for (c = 0; c < k; c++) {
                const uint64_t prod = amplitude(pr, out, c) * (uint64_t)big;
                if (out->w[c] > 0 && prod > 0 && (least == 0 || prod < least)) {
                    least = prod;
                }
            }
            cover = a_frac + pr->f_big_phi - bit_length(least);
            best = best > cover ? best : cover;
        }
        out->g_frac = best < lo ? lo : (best > hi ? hi : best);
    }
    return GAME_OK;
}
