#ifndef SELM_VECTORISED_H_
#define SELM_VECTORISED_H_

/**
 * The hot loops are compiled twice, for AVX2 and FMA (x86-64-v3) and for the baseline, and the loader picks one
 * by the CPU (GCC function multiversioning). The library itself stays baseline x86-64, so one build runs on any
 * x86-64 machine. Results can differ in the last bits between machines with and without AVX2 (FMA contracts);
 * on one machine they do not change.
 */
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define SELM_VECTORISED __attribute__((target_clones("arch=x86-64-v3", "default")))
/** Integer-only loops gain from AVX-512 as well, and give the same numbers on every variant. */
#define SELM_VECTORISED_INTEGER __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#else
#define SELM_VECTORISED
#define SELM_VECTORISED_INTEGER
#endif

#endif
