// Run-time dispatch to AVX2, in one place: the kernels that have an AVX2 path compile it with
// __attribute__((target("avx2"))) under GRASPFIND_AVX2 and take it where avx2_enabled() says so;
// everywhere else they take their scalar path, which gives the same bits.
#pragma once

#include "graspfind/simd.hpp"

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define GRASPFIND_AVX2 1
#include <immintrin.h>
#endif
