/* Products of few rows against a matrix, out (c, k) = x (c, n) @ m (n, k), all row-major and
 * contiguous: the modal <-> nodal projections and the constrained solve of the step loop
 * (projection.rows_product_into). Each entry of out is the sum over i of x[r, i] m[i, col] in
 * the order of i, whatever the other rows and columns, so that a row's result is the same alone
 * or in a batch. Two rows at a time, up to 16 columns of sums in registers over the whole sum
 * (4-wide double vectors; the last columns of a row short of a whole vector are read into one
 * with zeros, so that every sum takes the same vector operation, FMA where the clone has it):
 * the matrix is read once per pair of rows and out is written once. Plain C: no Python header.
 */
#include <string.h>

#include "native.h"

#define VECTORS 4
#define WIDTH (4 * VECTORS) /* columns per block: 2 WIDTH sums in registers */

/* One block of 4 vectors + cols (< 4) columns of m against rows x0, x1 into o0, o1: each sum
 * over i < n. Inlined with constant vectors and cols, so the sums stay in registers. */
static inline __attribute__((always_inline)) void block(long long n, long long k, int vectors,
                                                        int cols, const double *x0,
                                                        const double *x1, const double *m,
                                                        double *o0, double *o1)
{
    v4 a[VECTORS + 1], b[VECTORS + 1];
    for (int j = 0; j <= vectors; j++)
        a[j] = b[j] = (v4){0.0, 0.0, 0.0, 0.0};
    for (long long i = 0; i < n; i++) {
        const double *row = m + i * k;
        double s0 = x0[i], s1 = x1[i];
        for (int j = 0; j < vectors; j++) {
            v4 mv = load(row + 4 * j);
            a[j] += s0 * mv;
            b[j] += s1 * mv;
        }
        if (cols) {
            const double *rest = row + 4 * vectors;
            v4 mv = {rest[0], cols > 1 ? rest[1] : 0.0, cols > 2 ? rest[2] : 0.0, 0.0};
            a[vectors] += s0 * mv;
            b[vectors] += s1 * mv;
        }
    }
    memcpy(o0, a, vectors * sizeof(v4) + cols * sizeof(double));
    memcpy(o1, b, vectors * sizeof(v4) + cols * sizeof(double));
}

/* The last columns of a row pair (fewer than WIDTH: 4 vectors + cols), by constant shapes. */
static inline __attribute__((always_inline)) void tail(long long n, long long k, int last,
                                                       const double *x0, const double *x1,
                                                       const double *m, double *o0, double *o1)
{
    switch (last) {
#define CASE(v, c) \
    case 4 * (v) + (c): \
        block(n, k, v, c, x0, x1, m, o0, o1); \
        break;
#define CASES(v) CASE(v, 0) CASE(v, 1) CASE(v, 2) CASE(v, 3)
        CASES(0)
        CASES(1)
        CASES(2)
        CASES(3)
#undef CASES
#undef CASE
    }
}

/* out (c, k) = x (c, n) @ m (n, k). An odd last row is computed in both halves of a pair and
 * written once. */
CLONES void ds_rows_product(long long c, long long n, long long k, const double *x,
                            const double *m, double *out)
{
    double spare[WIDTH];
    for (long long r = 0; r < c; r += 2) {
        const double *x0 = x + r * n;
        const double *x1 = r + 1 < c ? x0 + n : x0;
        double *o0 = out + r * k;
        int pair = r + 1 < c;
        long long col = 0;
        for (; col + WIDTH <= k; col += WIDTH)
            block(n, k, VECTORS, 0, x0, x1, m + col, o0 + col, pair ? o0 + k + col : spare);
        if (col < k)
            tail(n, k, (int)(k - col), x0, x1, m + col, o0 + col, pair ? o0 + k + col : spare);
    }
}
