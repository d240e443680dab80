// Run-time choice of instruction set for the hot loops.  The shipped binary
// targets baseline x86-64; a function marked MICROSNAP_CPU_CLONES is compiled
// three times (AVX-512 level x86-64-v4, AVX2, baseline) and the loader picks
// the best one the CPU has (GCC target_clones, an ifunc).  Elsewhere, or with
// MICROSNAP_NO_CLONES defined, it is an ordinary function.
#pragma once

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && \
    !defined(MICROSNAP_NO_CLONES)
#define MICROSNAP_CPU_CLONES __attribute__((target_clones("arch=x86-64-v4", "avx2", "default")))
#else
#define MICROSNAP_CPU_CLONES
#endif
