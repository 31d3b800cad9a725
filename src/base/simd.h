/* simd.h - the vector helpers of the hot loops (the solver's local step,
 * its dense kernels and triangular solves): GCC's vector extensions and
 * the per-architecture clones of the functions that use them. */
#ifndef KIRI_BASE_SIMD_H
#define KIRI_BASE_SIMD_H

/* Hot kernels in three builds, picked at load time: AVX-512, AVX2 and FMA,
 * and the baseline (which build is fastest for which kernel: see
 * docs/performance.md). */
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define KIRI_CLONES __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#else
#define KIRI_CLONES
#endif

/* Four doubles as one vector (GCC's vector extensions): AVX registers in
 * the x86-64-v4 and v3 clones, SSE pairs in the baseline one. Loads and
 * stores are macros: a function taking or returning a vector would change
 * the ABI between the clones. */
typedef double v4d __attribute__((vector_size(32)));
typedef double v4du __attribute__((vector_size(32), aligned(8), may_alias));
#define load4_d(p) (*(const v4du *)(p))
/* four floats as doubles: spelt element by element, GCC 12 makes it the one
 * vcvtps2pd from memory; __builtin_convertvector of a float vector became a
 * load, a shuffle, two half conversions and an insert */
#define load4_f(p) ((v4d){(p)[0], (p)[1], (p)[2], (p)[3]})
#define store4(p, v) (*(v4du *)(p) = (v))
#define hsum4(v) (((v)[0] + (v)[1]) + ((v)[2] + (v)[3]))

#endif
