/* Products of few rows against a matrix, out (c, k) = x (c, n) @ m (n, k), all row-major and
 * contiguous: the modal <-> nodal projections and the constrained solve of the step loop
 * (projection.rows_product). Each entry of out is the sum over i of x[r, i] m[i, col] in the
 * order of i, whatever the other rows, so that a row's result is the same alone or in a batch.
 * Two rows at a time, 16 columns in registers over the whole sum (4-wide double vectors): the
 * matrix is read once per pair of rows and out is written once. Plain C: no Python header.
 */
#include <string.h>

#include "native.h"

#define VECTORS 4
#define WIDTH (4 * VECTORS) /* columns per block: 2 WIDTH sums in registers */
#define SEGMENT 64 /* rows of m per zero-padded copy of the last columns (8 KiB of stack) */

/* The sums of one block: a, b (VECTORS each) += x0[i], x1[i] times row i of m, over i < n. */
static inline __attribute__((always_inline)) void sums(long long n, long long k,
                                                       const double *x0, const double *x1,
                                                       const double *m, v4 *a, v4 *b)
{
    for (long long i = 0; i < n; i++) {
        const double *row = m + i * k;
        double s0 = x0[i], s1 = x1[i];
        for (int j = 0; j < VECTORS; j++) {
            v4 mv = load(row + 4 * j);
            a[j] += s0 * mv;
            b[j] += s1 * mv;
        }
    }
}

/* Columns [0, cols) of m against rows x0, x1 into o0, o1 (o1 NULL: x1 is x0, one row out).
 * With cols < WIDTH (the last columns) m is read through zero-padded copies of SEGMENT rows,
 * so that every column takes the same operations as in a full block. */
static inline __attribute__((always_inline)) void block(long long n, long long k, int cols,
                                                        const double *x0, const double *x1,
                                                        const double *m, double *o0,
                                                        double *o1)
{
    v4 a[VECTORS], b[VECTORS];
    double pad[SEGMENT * WIDTH];
    for (int j = 0; j < VECTORS; j++)
        a[j] = b[j] = (v4){0.0, 0.0, 0.0, 0.0};
    if (cols == WIDTH) {
        sums(n, k, x0, x1, m, a, b);
        memcpy(o0, a, sizeof a);
        if (o1)
            memcpy(o1, b, sizeof b);
        return;
    }
    for (long long start = 0; start < n; start += SEGMENT) {
        long long rows = n - start < SEGMENT ? n - start : SEGMENT;
        for (long long i = 0; i < rows; i++)
            for (int j = 0; j < WIDTH; j++)
                pad[i * WIDTH + j] = j < cols ? m[(start + i) * k + j] : 0.0;
        sums(rows, WIDTH, x0 + start, x1 + start, pad, a, b);
    }
    memcpy(pad, a, sizeof a);
    memcpy(o0, pad, cols * sizeof(double));
    if (o1) {
        memcpy(pad, b, sizeof b);
        memcpy(o1, pad, cols * sizeof(double));
    }
}

/* out (c, k) = x (c, n) @ m (n, k). */
CLONES void ds_rows_product(long long c, long long n, long long k, const double *x,
                            const double *m, double *out)
{
    for (long long r = 0; r < c; r += 2) {
        const double *x0 = x + r * n;
        const double *x1 = r + 1 < c ? x0 + n : x0; /* an odd last row: computed twice */
        double *o0 = out + r * k;
        double *o1 = r + 1 < c ? o0 + k : NULL;
        for (long long col = 0; col < k; col += WIDTH) {
            int cols = k - col < WIDTH ? (int)(k - col) : WIDTH;
            block(n, k, cols, x0, x1, m + col, o0 + col, o1 ? o1 + col : NULL);
        }
    }
}
