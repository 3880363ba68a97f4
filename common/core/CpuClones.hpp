#pragma once
// CORAL_CPU_CLONES before a function compiles it twice, for x86-64-v3 (AVX2, FMA, BMI2: x86
// CPUs since 2013 - 2015) and for baseline x86-64, and picks the copy for the running CPU when
// the program loads (GCC's target_clones, an ifunc). For the elevation map's per-point and
// per-cell loops, which the baseline build runs with SSE2 only: 20% less time for a scan's
// integration (bench_elevation). The project builds with -ffp-contract=off
// (CMakeLists.txt), so that the clones compute the same numbers as the baseline (no fused
// multiply-adds). Empty for other compilers (clang 14 refuses it on members) and CPUs.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__ELF__)
#define CORAL_CPU_CLONES __attribute__((target_clones("arch=x86-64-v3", "default")))
#else
#define CORAL_CPU_CLONES
#endif
