/* Products of few rows against a matrix, out (c, k) = x (c, n) @ m (n, k), all row-major and
 * contiguous: the modal <-> nodal projections and the constrained solve of the step loop
 * (projection.rows_product_into). Each entry of out is the sum over i of x[r, i] m[i, col] in
 * the order of i, whatever the other rows and columns, so that a row's result is the same alone
 * or in a batch. Four rows at a time by 8 columns, then two rows by 16: the sums of a block stay
 * in registers over the whole sum (4-wide double vectors; the last columns of a row short of a
 * whole vector are read into one with zeros, so that every sum takes the same vector operation,
 * FMA where the clone has it), the matrix is read once per block of rows and out is written
 * once. Plain C: no Python header.
 */
#include <string.h>

#include "native.h"

#define MAX_ROWS 4
#define MAX_VECTORS 4

/* One block of `rows` rows x[] by 4 `vectors` + `cols` (< 4) columns of m into o[]: each sum
 * over i < n. Inlined with constant rows, vectors and cols, so the sums stay in registers. */
static inline __attribute__((always_inline)) void block(long long n, long long k, int rows,
                                                        int vectors, int cols,
                                                        const double *const *x,
                                                        const double *m, double *const *o)
{
    v4 s[MAX_ROWS][MAX_VECTORS + 1];
    for (int r = 0; r < rows; r++)
        for (int j = 0; j <= vectors; j++)
            s[r][j] = (v4){0.0, 0.0, 0.0, 0.0};
    for (long long i = 0; i < n; i++) {
        const double *row = m + i * k;
        double xi[MAX_ROWS];
        for (int r = 0; r < rows; r++)
            xi[r] = x[r][i];
        for (int j = 0; j < vectors; j++) {
            v4 mv = load(row + 4 * j);
            for (int r = 0; r < rows; r++)
                s[r][j] += xi[r] * mv;
        }
        if (cols) {
            const double *rest = row + 4 * vectors;
            v4 mv = {rest[0], cols > 1 ? rest[1] : 0.0, cols > 2 ? rest[2] : 0.0, 0.0};
            for (int r = 0; r < rows; r++)
                s[r][vectors] += xi[r] * mv;
        }
    }
    for (int r = 0; r < rows; r++)
        memcpy(o[r], s[r], vectors * sizeof(v4) + cols * sizeof(double));
}

/* The columns of a block of rows: whole blocks of 4 `vectors`, then the last columns, by
 * constant shapes. */
static inline __attribute__((always_inline)) void columns(long long n, long long k, int rows,
                                                          int vectors, const double *const *x,
                                                          const double *m, double *const *o)
{
    long long width = 4 * vectors, col = 0;
    double *at[MAX_ROWS];
    for (; col + width <= k; col += width) {
        for (int r = 0; r < rows; r++)
            at[r] = o[r] + col;
        block(n, k, rows, vectors, 0, x, m + col, at);
    }
    for (int r = 0; r < rows; r++)
        at[r] = o[r] + col;
    switch (k - col) {
#define CASE(v, c) \
    case 4 * (v) + (c): \
        if ((v) < vectors) \
            block(n, k, rows, v, c, x, m + col, at); \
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

/* The blocks of 4, 2 and 1 rows as functions of their own (registers allocated per shape). */
#define ROWS_BLOCK(name, rows, vectors) \
    CLONES __attribute__((noinline)) static void name(long long n, long long k, \
                                                      const double *const *x, const double *m, \
                                                      double *const *o) \
    { \
        columns(n, k, rows, vectors, x, m, o); \
    }
ROWS_BLOCK(four_rows, 4, 2)
ROWS_BLOCK(two_rows, 2, 4)
ROWS_BLOCK(one_row, 1, 4)

/* out (c, k) = x (c, n) @ m (n, k): blocks of 4 rows, then of 2, then the last row alone. */
CLONES void ds_rows_product(long long c, long long n, long long k, const double *x,
                            const double *m, double *out)
{
    long long r = 0;
    for (; r + 4 <= c; r += 4) {
        const double *xs[4] = {x + r * n, x + (r + 1) * n, x + (r + 2) * n, x + (r + 3) * n};
        double *os[4] = {out + r * k, out + (r + 1) * k, out + (r + 2) * k, out + (r + 3) * k};
        four_rows(n, k, xs, m, os);
    }
    if (r + 2 <= c) {
        const double *xs[2] = {x + r * n, x + (r + 1) * n};
        double *os[2] = {out + r * k, out + (r + 1) * k};
        two_rows(n, k, xs, m, os);
        r += 2;
    }
    if (r < c) {
        const double *xs[1] = {x + r * n};
        double *os[1] = {out + r * k};
        one_row(n, k, xs, m, os);
    }
}
