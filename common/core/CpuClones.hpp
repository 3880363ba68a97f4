#pragma once
// CORAL_CPU_CLONES before a function compiles it three times, for x86-64-v4 (AVX-512: Intel
// since 2017, AMD Zen 4), x86-64-v3 (AVX2, FMA, BMI2: x86 CPUs since 2013 - 2015) and baseline
// x86-64, and picks the copy for the running CPU when the program loads (GCC's target_clones,
// an ifunc). For the elevation map's per-point and per-cell loops and the registration's
// sampler, which the baseline build runs with SSE2 only: a scan's integration 2.07 -> 1.28 ms
// (bench_elevation, v3 then v4). The project builds with -ffp-contract=off (CMakeLists.txt), so
// that the clones compute the same numbers as the baseline (no fused multiply-adds); the test
// CpuClones.ElevationMapAndImagesAsTheBaseline (tests/clones) checks it. Empty for other
// compilers (clang 14 refuses it on members) and CPUs.
#ifndef CORAL_CPU_CLONES  // -DCORAL_CPU_CLONES= builds the baseline copy only
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__ELF__)
#define CORAL_CPU_CLONES \
    __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#else
#define CORAL_CPU_CLONES
#endif
#endif
