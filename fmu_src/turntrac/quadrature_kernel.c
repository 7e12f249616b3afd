/* The numerics of the soil cells (turntrac/soil_cells.py): their grid's motion (SoilCells.advance) and their
 * outputs (SoilCells.outputs, _PowerLawQuadrature).
 *
 * Numerics only: no equation of the model is written here (the creep and the fresh soil of Eq 1, the sinkage
 * and the shear stress of Eq 2 are computed by the package's numpy code and come in as numbers).
 * Compiled by build_native.py into turntrac/lib/<platform>/ and called through ctypes (turntrac/native.py):
 * one call instead of some twenty numpy calls on arrays of a few hundred numbers, whose cost is the calls.
 * Standard C99 and libm only; no global state (every buffer is the caller's), so instances and threads
 * never share anything.
 *
 * turntrac_powerlaw_quadrature(m, d, y, cap, weight, work, out):
 *   d, y    (2, m) row-major: the distances behind each crawler's leading end (d[c][0] = 0, increasing)
 *           and the integrand there (y = 0 at d = 0);
 *   cap     y is integrated as min(y, cap); INFINITY for no cap;
 *   weight  (2m - 1): the curvature correction's weight of each interval of the joined run of columns
 *           (interval m - 1 joins the crawlers and is not one), 0 where the correction does not apply;
 *   work    5 * 2m doubles of scratch;
 *   out     the two integrals ∫ min(y, cap) dd, per crawler.
 *
 * The rule (see _PowerLawQuadrature): in each interval y ∝ d^k through its end values, so its integral is
 * ΔD / (k + 1) with D = d·min(y, cap) and k + 1 = Δlog D / Δlog d; an interval from d = 0 takes the
 * exponent of the next one (and the one after it when the first cell lies at d = 0); where k <= -0.9, where
 * the exponent is infinite (y = 0 at the start of an interval after d = 0) or not a number, the trapezoid
 * rule; an interval where y crosses the cap is split where its
 * interpolant crosses (crossing_area). Each interval with a weight then loses the curvature correction
 * w (k_(j+1) - k_(j-1)) h_j of its integral (h_j its width in log d), except the intervals that use the
 * trapezoid rule or cross the cap, and their neighbours. A crawler whose correction is not finite gets
 * the rule without it.
 */
#include <math.h>
#include <string.h>

/* ∫ min(P, cap) over interval j of one crawler's row (d, y), where the interpolant P crosses the cap: the
 * power law through the interval's uncapped ends (the next interval's exponent for an interval from d = 0,
 * when the row has that interval: n_after = 3 columns from j), else a line. */
static double crossing_area(const double *d, const double *y, int j, int n_after, double cap)
{
    double d0 = d[j], d1 = d[j + 1], y0 = y[j], y1 = y[j + 1];
    int i = (d0 == 0.0 && n_after == 3) ? j + 1 : j; /* the interval whose exponent is taken */
    double k = NAN;
    if (y[i] > 0.0 && y[i + 1] > 0.0 && 0.0 < d[i] && d[i] < d[i + 1])
        k = log(y[i + 1] / y[i]) / log(d[i + 1] / d[i]);
    if (isfinite(k) && k > -0.9) {
        /* the power law reaches the cap at d1 (cap/y1)^(1/k), within [d0, d1]: in logarithms (no overflow
           for k -> 0) */
        double e = k != 0.0 ? log(cap / y1) / k : (cap == y1 ? 0.0 : copysign(INFINITY, cap - y1));
        double dc = d1;
        if (e < 0.0) {
            dc = d1 * exp(e);
            if (dc < d0)
                dc = d0;
        }
        if (y0 < cap) /* rising through the cap */
            return (dc * cap - d0 * y0) / (k + 1.0) + cap * (d1 - dc);
        return cap * (dc - d0) + (d1 * y1 - dc * cap) / (k + 1.0);
    }
    double dc = d0 + (cap - y0) / (y1 - y0) * (d1 - d0); /* a line */
    if (y0 < cap)
        return 0.5 * (y0 + cap) * (dc - d0) + cap * (d1 - dc);
    return cap * (dc - d0) + 0.5 * (cap + y1) * (d1 - dc);
}

static double capped(double y, double cap)
{
    return y > cap ? cap : y; /* (a NaN stays NaN, as numpy's minimum) */
}

void turntrac_powerlaw_quadrature(int m, const double *d, const double *y, double cap, const double *weight,
                                  double *work, double *out)
{
    const int columns = 2 * m, intervals = columns - 1;
    double *D = work, *h = work + columns, *k1 = work + 2 * columns, *area = work + 3 * columns;
    double *dk = work + 4 * columns;
    int i, c, fallback = 0;

    /* exponents k + 1 of every interval, and the widths h in log d */
    double log_d0 = 0.0, log_D0 = 0.0;
    for (i = 0; i < columns; i++) {
        D[i] = d[i] * capped(y[i], cap);
        double log_d1 = log(d[i]), log_D1 = log(D[i]);
        if (i > 0) {
            h[i - 1] = log_d1 - log_d0;
            k1[i - 1] = (log_D1 - log_D0) / h[i - 1];
        }
        log_d0 = log_d1;
        log_D0 = log_D1;
    }
    /* an interval from d = 0 takes the exponent of the next (two, when the first cell lies at d = 0) */
    for (c = 0; c < 2; c++) {
        int o = c * m;
        if (d[o + 1] == 0.0)
            k1[o] = k1[o + 1] = k1[o + 2];
        else
            k1[o] = k1[o + 1];
    }
    k1[m - 1] = 1.0; /* (the pair of columns across the crawlers) */

    for (i = 0; i < intervals; i++) {
        area[i] = (D[i + 1] - D[i]) / k1[i];
        if (!(k1[i] > 0.1 && k1[i] < INFINITY))
            fallback = 1;
    }
    /* curvature correction: where log D is not linear in log d, its chord misses it by about
       -(c/2)(λ - λ0)(λ1 - λ) (λ = log d, c the second derivative), and the interval's integral by -c h²/12
       relative; c ≈ (k_(j+1) - k_(j-1))/(2h) */
    dk[0] = dk[intervals - 1] = 0.0;
    for (i = 1; i < intervals - 1; i++)
        dk[i] = weight[i] > 0.0 ? (k1[i + 1] - k1[i - 1]) * h[i] * weight[i] * area[i] : 0.0;
    if (fallback) { /* the trapezoid rule there, and no correction there or next to it */
        for (i = 0; i < intervals; i++) {
            if (k1[i] > 0.1 && k1[i] < INFINITY)
                continue;
            area[i] = 0.5 * (capped(y[i], cap) + capped(y[i + 1], cap)) * (d[i + 1] - d[i]);
            if (i > 0)
                dk[i - 1] = 0.0;
            dk[i] = 0.0;
            if (i + 1 < intervals)
                dk[i + 1] = 0.0;
        }
    }
    if (cap < INFINITY) { /* the intervals that cross the cap: split, no correction there or next to them */
        for (i = 0; i < intervals; i++) {
            if (i == m - 1 || (y[i] < cap) == (y[i + 1] < cap))
                continue;
            c = i / m;
            int j = i - c * m;
            area[i] = crossing_area(d + c * m, y + c * m, j, j + 3 <= m ? 3 : m - j, cap);
            if (i > 0)
                dk[i - 1] = 0.0;
            dk[i] = 0.0;
            if (i + 1 < intervals)
                dk[i + 1] = 0.0;
        }
    }
    area[m - 1] = dk[m - 1] = 0.0;

    for (c = 0; c < 2; c++) {
        double rule = 0.0, correction = 0.0;
        for (i = c * m; i < (c ? intervals : m); i++) {
            rule += area[i];
            correction += dk[i];
        }
        out[c] = isfinite(correction) ? rule - correction : rule;
    }
}

/* Linear extrapolation from the last two cells (b, n) to the trailing end, w = (Δξ - ψ)/Δξ cells beyond
 * the last, kept at least ``floor`` (the field's bound: a profile that falls steeply towards the trailing
 * end, as after a reversal, would overshoot it). */
static double trailing(double b, double n, double w, double floor)
{
    double x = n + (n - b) * w;
    return x < floor ? floor : x; /* (a NaN stays NaN, as Python's max(x, floor)) */
}

/* The arguments of turntrac_cell_outputs, in one struct: a call through ctypes costs about 0.1 µs an
 * argument (turntrac/native.py declares the same fields, in this order). */
struct turntrac_cells {
    int m;                 /* columns per crawler, N + 2: the leading-end point, the N cells, the trailing end */
    int with_q, with_tau;  /* whether to compute out[4 + c] from q, out[6 + c] from tau */
    double dxi, L;         /* the cell spacing and the contact length [m] */
    double z_min, cap;     /* the bound of z (σ/Ẽ1) [m]; the cap of τ (INFINITY for none) [Pa] */
    const double *psi;     /* (2): the distance of the first cell behind the leading end [m] */
    const double *z, *q;   /* (2, m): the sinkage [m] and ∫z dt [m·s] (their trailing-end columns not read) */
    double *tau;           /* (2, m): the shear stress [Pa]; its trailing-end column is written */
    const double *d, *weight;
    double *work, *out;    /* as for turntrac_powerlaw_quadrature; out: 8 doubles */
};

/* The outputs of the soil cells from their fields, per crawler c:
 *   out[c]      mean sinkage (1/L)∫z over the contact length, trapezoid rule on the grid 0, ψ, ψ + Δξ, ...,
 *               L, with z at the trailing end extrapolated (out[2 + c]);
 *   out[2 + c]  the rut depth: z extrapolated to the trailing end, at least z_min;
 *   out[4 + c]  q extrapolated to the trailing end, at least 0 (with_q; else untouched);
 *   out[6 + c]  ∫ min(τ, cap) over the contact length by the power-law rule (with_tau; else untouched),
 *               τ at the trailing end extrapolated (at least 0) and written to its last column. */
void turntrac_cell_outputs(const struct turntrac_cells *a)
{
    int c, j, m = a->m, n = m - 2;
    for (c = 0; c < 2; c++) {
        const double *zc = a->z + c * m;
        double p = a->psi[c], dxi = a->dxi, w = 1.0 - p / dxi, inner = 0.0;
        for (j = 1; j <= n; j++)
            inner += zc[j];
        double zt = trailing(zc[n - 1], zc[n], w, a->z_min);
        a->out[2 + c] = zt;
        a->out[c] = (0.5 * p * (zc[0] + zc[1]) + dxi * (inner - 0.5 * (zc[1] + zc[n])) + 0.5 * (dxi - p) * (zc[n] + zt))
                    / a->L;
        if (a->with_q)
            a->out[4 + c] = trailing(a->q[c * m + n - 1], a->q[c * m + n], w, 0.0);
        if (a->with_tau)
            a->tau[c * m + m - 1] = trailing(a->tau[c * m + n - 1], a->tau[c * m + n], w, 0.0);
    }
    if (a->with_tau)
        turntrac_powerlaw_quadrature(m, a->d, a->tau, a->cap, a->weight, a->work, a->out + 6);
}

/* The arguments of turntrac_advance_grid (turntrac/native.py declares the same fields, in this order). */
struct turntrac_grid {
    int n;                     /* cells per crawler (the rows have n + 2 columns) */
    int entered0, entered1;    /* out: how many cells of fresh soil enter at each crawler's leading end (0..n) */
    double dt, dxi;            /* the step [s] and the cell spacing [m] */
    double u0, u1;             /* the crawler speeds [m/s] */
    double *f;                 /* (4, 2, n + 2): the fields ZK, AGE, SHEAR, Q of both crawlers */
    double *psi, *lead;        /* (2): the grid offsets [m] and the leading ends (+1 front, -1 rear) */
};

/* The grid's part of a step of the soil cells over dt at constant crawler speeds (SoilCells.advance, after the
 * creep of every cell): age + dt and shear + |u| dt in every column; for a moving crawler the point at the
 * leading end is fresh (every field 0); a reversal flips the order of its cells (ψ -> Δξ - ψ, the other end
 * leads); the offset moves by |u| dt, and the cells shift by the grid lines it crosses, at most n. The cells
 * that enter (entered0/1, from the leading end) are left for the caller to fill with fresh soil. */
void turntrac_advance_grid(struct turntrac_grid *g)
{
    int n = g->n, m = n + 2, c, j, k;
    double *f = g->f, dt = g->dt, dxi = g->dxi;
    for (c = 0; c < 2; c++) {
        double u = c ? g->u1 : g->u0, inc = fabs(u) * dt;
        double *age = f + (2 + c) * m, *shear = f + (4 + c) * m; /* rows [AGE][c], [SHEAR][c] */
        int entered = 0;
        for (j = 0; j < m; j++) {
            age[j] += dt;
            shear[j] += inc;
        }
        if (u != 0.0) {
            double speed = fabs(u), direction = u > 0.0 ? 1.0 : -1.0;
            for (k = 0; k < 4; k++)
                f[(2 * k + c) * m] = 0.0; /* fresh soil at the leading end */
            if (direction != g->lead[c]) { /* reversal: the other end leads now */
                for (k = 0; k < 4; k++) {
                    double *cells = f + (2 * k + c) * m + 1;
                    for (j = 0; j < n / 2; j++) {
                        double x = cells[j];
                        cells[j] = cells[n - 1 - j];
                        cells[n - 1 - j] = x;
                    }
                }
                g->psi[c] = dxi - g->psi[c];
                g->lead[c] = direction;
            }
            double moved = g->psi[c] + speed * dt, lines = floor(moved / dxi), psi = moved - lines * dxi;
            g->psi[c] = psi < 0.0 ? 0.0 : psi;
            if (lines > 0.0) {
                entered = lines < n ? (int)lines : n;
                for (k = 0; k < 4 && entered < n; k++) {
                    double *cells = f + (2 * k + c) * m + 1;
                    memmove(cells + entered, cells, (size_t)(n - entered) * sizeof(double));
                }
            }
        }
        if (c)
            g->entered1 = entered;
        else
            g->entered0 = entered;
    }
}
