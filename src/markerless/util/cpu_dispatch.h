// Function multi-versioning for hot kernels. The build targets baseline x86-64 (SSE2, no POPCNT,
// no AVX2), so a kernel that profits from newer instructions is compiled several times and the
// loader picks the best version the CPU supports (GCC target_clones, ifunc: needs glibc). On
// other compilers or platforms the macros are empty and the baseline version is the only one.
// Under ThreadSanitizer they are empty too: the loader runs the ifunc resolvers while relocating,
// before the TSan runtime is set up, and an instrumented resolver crashes there.
//   MARKERLESS_POPCNT_CLONES   baseline + POPCNT (std::popcount becomes one instruction instead
//                              of a libgcc call)
//   MARKERLESS_X86_64_V3_CLONES baseline + x86-64-v3 (AVX2, FMA, BMI2, POPCNT)
#pragma once

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && defined(__GLIBC__) && \
    !defined(__SANITIZE_THREAD__)
#define MARKERLESS_POPCNT_CLONES __attribute__((target_clones("popcnt", "default")))
#define MARKERLESS_X86_64_V3_CLONES __attribute__((target_clones("arch=x86-64-v3", "default")))
#else
#define MARKERLESS_POPCNT_CLONES
#define MARKERLESS_X86_64_V3_CLONES
#endif
