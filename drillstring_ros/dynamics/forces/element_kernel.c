/* The element loop of the nonlinear forces (finite strain and gyroscopic, forces.py docstring),
 * four Gauss points at a time in 4-wide double vectors: numba compiles the rest of the force
 * kernel, but LLVM vectorizes none of this loop there, and the vectors here take 0.4 of its time.
 * Called from element_forces.nodal_forces; see there for the arrays. Plain C: no Python header.
 */
#include <math.h>
#include <string.h>

#include "native.h"

typedef long long v4i __attribute__((vector_size(32)));

/* Rows of a packed table chunk (element_forces.PACKED_ROWS), each 4 Gauss points wide. */
enum {
    R_DU = 0, R_TX = 2, R_DTX = 4, R_DV = 6, R_TZ = 10, R_DTZ = 14, R_DW = 18, R_TY = 22,
    R_DTY = 26, R_WEIGHT = 30, R_STRAIN = 31, N_ROWS = 32
};
/* Columns of the section constants, one row per element. */
enum { C_YOUNG, C_AREA, C_INERTIA, C_POLAR, C_QUARTIC, C_DENSITY, N_CONSTS };

/* sin and cos by the reduction of fdlibm (x = n pi/2 + r, pi/2 as a 33-bit head and its tail:
 * n PIO2_1 is exact for |n| < 2^20) and its minimax polynomials on |r| <= pi/4; libm beyond
 * SINCOS_LIMIT rad. */
#define TWO_OVER_PI 6.36619772367581382433e-01
#define PIO2_1 1.57079632673412561417e+00
#define PIO2_1T 6.07710050650619224932e-11
#define SINCOS_LIMIT 1.0e6
#define S1 -1.66666666666666324348e-01
#define S2 8.33333333332248946124e-03
#define S3 -1.98412698298579493134e-04
#define S4 2.75573137070700676789e-06
#define S5 -2.50507602534068634195e-08
#define S6 1.58969099521155010221e-10
#define K1 4.16666666666666019037e-02
#define K2 -1.38888888888741095749e-03
#define K3 2.48015872894767294178e-05
#define K4 -2.75573143513906633035e-07
#define K5 2.08757232129817482790e-09
#define K6 -1.13596475577881948265e-11

static inline double lane_sum(v4 x) { return (x[0] + x[1]) + (x[2] + x[3]); }

static inline v4 select(v4i mask, v4 yes, v4 no)
{
    return (v4)(((v4i)yes & mask) | ((v4i)no & ~mask));
}

static inline void sincos4(v4 x, v4 *sn, v4 *cs)
{
    const v4i sign = {(long long)1 << 63, (long long)1 << 63, (long long)1 << 63,
                      (long long)1 << 63};
    int large = 0;
    v4 n;
    for (int l = 0; l < 4; l++) {
        large |= fabs(x[l]) > SINCOS_LIMIT;
        n[l] = floor(x[l] * TWO_OVER_PI + 0.5);
    }
    if (large) {
        for (int l = 0; l < 4; l++) {
            (*sn)[l] = sin(x[l]);
            (*cs)[l] = cos(x[l]);
        }
        return;
    }
    v4 r = (x - n * PIO2_1) - n * PIO2_1T;
    v4 z = r * r;
    v4 s = r + r * z * (S1 + z * (S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)))));
    v4 hz = 0.5 * z;
    v4 w = 1.0 - hz;
    v4 c = w + (((1.0 - w) - hz) + z * z * (K1 + z * (K2 + z * (K3 + z * (K4 + z * (K5 + z * K6))))));
    v4i quadrant = __builtin_convertvector(n, v4i) & 3;
    v4i odd = (quadrant & 1) != 0;
    v4i flip_sin = (quadrant & 2) != 0;
    v4i flip_cos = (quadrant == 1) | (quadrant == 2);
    *sn = (v4)((v4i)select(odd, c, s) ^ (flip_sin & sign));
    *cs = (v4)((v4i)select(odd, s, c) ^ (flip_cos & sign));
}

/* sn, cs (n) = sin x, cos x of the array x (n, rad), as the element loop computes them. */
CLONES __attribute__((visibility("default"))) void
ds_sincos(long long n, const double *x, double *sn, double *cs)
{
    for (long long i = 0; i < n; i += 4) {
        v4 xi = {0.0, 0.0, 0.0, 0.0}, s, c;
        long long m = n - i < 4 ? n - i : 4;
        memcpy(&xi, x + i, m * sizeof(double));
        sincos4(xi, &s, &c);
        memcpy(sn + i, &s, m * sizeof(double));
        memcpy(cs + i, &c, m * sizeof(double));
    }
}

/* Adds the element forces to fa, ft (n_el + 1) and fy, fz (2 n_el + 2). packed: n_el x n_chunk
 * chunks of N_ROWS x 4 doubles; consts: n_el x N_CONSTS; d, v, acc: the nodal displacement,
 * velocity and acceleration fields (projection.nodal_rows: u, θx on the n = n_el + 1 nodes,
 * then (v, θz) and (w, θy) interleaved, 6 n values each). */
CLONES __attribute__((visibility("default"))) void
ds_element_forces(long long n_el, long long n_chunk, const double *packed, const double *consts,
                  const double *d, const double *v, const double *acc,
                  long long finite_strain, long long gyroscopic, double *fa, double *ft,
                  double *fy, double *fz)
{
    const v4 zero = {0.0, 0.0, 0.0, 0.0};
    const long long n = n_el + 1;
    const double *ua = d, *tx = d + n, *txv = v + n, *txa = acc + n;
    for (long long e = 0; e < n_el; e++) {
        const double *k = consts + N_CONSTS * e;
        const double em = k[C_YOUNG], a = k[C_AREA], ii = k[C_INERTIA], ip = k[C_POLAR];
        const double i4 = k[C_QUARTIC], rip = k[C_DENSITY] * ip;
        /* the element's four lateral DOFs in each field: y[j] of the xy plane, z[j] of xz */
        const long long ly = 2 * n + 2 * e, lz = 4 * n + 2 * e;
        double sfa[2] = {0.0, 0.0}, sft[2] = {0.0, 0.0};
        double sfy[4] = {0.0, 0.0, 0.0, 0.0}, sfz[4] = {0.0, 0.0, 0.0, 0.0};
        for (long long c = 0; c < n_chunk; c++) {
            const double *p = packed + (e * n_chunk + c) * N_ROWS * 4;
#define ROW(r) load(p + 4 * (r))
            v4 du = ROW(R_DU) * ua[e] + ROW(R_DU + 1) * ua[e + 1];
            v4 dtx = ROW(R_DTX) * tx[e] + ROW(R_DTX + 1) * tx[e + 1];
            v4 txd = ROW(R_TX) * txv[e] + ROW(R_TX + 1) * txv[e + 1];
            v4 txdd = ROW(R_TX) * txa[e] + ROW(R_TX + 1) * txa[e + 1];
            v4 dv = zero, tz = zero, dtz = zero, tzd = zero, tzdd = zero;
            v4 dw = zero, ty = zero, dty = zero, tyd = zero, tydd = zero;
            for (int j = 0; j < 4; j++) {
                dv += ROW(R_DV + j) * d[ly + j];
                tz += ROW(R_TZ + j) * d[ly + j];
                dtz += ROW(R_DTZ + j) * d[ly + j];
                tzd += ROW(R_TZ + j) * v[ly + j];
                tzdd += ROW(R_TZ + j) * acc[ly + j];
                dw += ROW(R_DW + j) * d[lz + j];
                ty += ROW(R_TY + j) * d[lz + j];
                dty += ROW(R_DTY + j) * d[lz + j];
                tyd += ROW(R_TY + j) * v[lz + j];
                tydd += ROW(R_TY + j) * acc[lz + j];
            }
            v4 g_du = zero, g_tx = zero, g_dtx = zero, g_dv = zero, g_dtz = zero;
            v4 g_dw = zero, g_dty = zero, h_tx = zero, h_ty = zero, h_tz = zero;
            if (finite_strain) {
                v4 sn, cs;
                sincos4(ROW(R_TX) * tx[e] + ROW(R_TX + 1) * tx[e + 1], &sn, &cs);
                v4 pp = dv * dv + dw * dw;
                v4 vs = dv * sn - dw * cs, vc = dv * cs + dw * sn;
                v4 s_t = dtz * vs - dty * vc;
                v4 dtx2 = dtx * dtx;
                g_du = em * (0.5 * a * pp + 0.5 * ip * dtx2);
                g_tx = em * ii * dtx * (dtz * vc + dty * vs);
                g_dtx = em * (ip * dtx * (ROW(R_STRAIN) + du) + ip * dtx * pp
                              + 0.5 * i4 * dtx2 * dtx + ii * s_t);
                g_dv = em * (a * du * dv + 0.5 * a * pp * dv + ip * dtx2 * dv
                             + ii * dtx * (dtz * sn - dty * cs));
                g_dtz = em * ii * dtx * vs;
                g_dw = em * (a * du * dw + 0.5 * a * pp * dw + ip * dtx2 * dw
                             - ii * dtx * (dtz * cs + dty * sn));
                g_dty = -em * ii * dtx * vc;
            }
            if (gyroscopic) {
                h_tx = -0.5 * rip * (tz * tydd - ty * tzdd);
                h_ty = -rip * (txd * tzd + 0.5 * txdd * tz);
                h_tz = rip * (txd * tyd + 0.5 * txdd * ty);
            }
            const v4 wgt = ROW(R_WEIGHT);
            const v4 w_du = wgt * g_du, w_tx = wgt * (h_tx - g_tx), w_dtx = wgt * g_dtx;
            const v4 w_dv = wgt * g_dv, w_tz = wgt * h_tz, w_dtz = wgt * g_dtz;
            const v4 w_dw = wgt * g_dw, w_ty = wgt * h_ty, w_dty = wgt * g_dty;
            for (int j = 0; j < 2; j++) {
                sfa[j] -= lane_sum(w_du * ROW(R_DU + j));
                sft[j] += lane_sum(w_tx * ROW(R_TX + j) - w_dtx * ROW(R_DTX + j));
            }
            for (int j = 0; j < 4; j++) {
                sfy[j] += lane_sum(w_tz * ROW(R_TZ + j) - w_dv * ROW(R_DV + j)
                                   - w_dtz * ROW(R_DTZ + j));
                sfz[j] += lane_sum(w_ty * ROW(R_TY + j) - w_dw * ROW(R_DW + j)
                                   - w_dty * ROW(R_DTY + j));
            }
#undef ROW
        }
        for (int j = 0; j < 2; j++) {
            fa[e + j] += sfa[j];
            ft[e + j] += sft[j];
        }
        for (int j = 0; j < 4; j++) {
            fy[2 * e + j] += sfy[j];
            fz[2 * e + j] += sfz[j];
        }
    }
}
