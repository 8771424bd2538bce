// Function multi-versioning for the hot kernels: compiled for x86-64-v4
// (AVX-512), x86-64-v3 (AVX2, FMA) and the baseline, the loader picks the best
// the CPU has (GCC target_clones). No -march for the rest of the project.
#pragma once

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && defined(__gnu_linux__)
#define DANGERFIELD_X86_CLONES \
  __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#else
#define DANGERFIELD_X86_CLONES
#endif
