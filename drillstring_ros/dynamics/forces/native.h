/* What the C loops of the step share (native.py loads them as one library): 4-wide double
 * vectors (GCC vector extensions), unaligned loads of them, and the function clones. */
#ifndef DRILLSTRING_NATIVE_H
#define DRILLSTRING_NATIVE_H

#include <string.h>

typedef double v4 __attribute__((vector_size(32)));

/* Function clones for x86-64-v3 (AVX2, FMA) and the baseline, chosen when the library loads. */
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define CLONES __attribute__((target_clones("arch=x86-64-v3", "default")))
#else
#define CLONES
#endif

static inline v4 load(const double *p)
{
    v4 r;
    memcpy(&r, p, sizeof r);
    return r;
}

#endif
