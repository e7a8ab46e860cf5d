// Run-time dispatch to AVX2, in one place: under GRASPFIND_AVX2 the stages that have an AVX2 kernel
// (kernels/*_avx2.cpp, compiled with -mavx2) call it where avx2_enabled() says so; everywhere else
// they take their scalar path, which gives the same bits.
#pragma once

#include "graspfind/simd.hpp"

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define GRASPFIND_AVX2 1
#include <immintrin.h>
#endif

#ifdef GRASPFIND_AVX2
namespace graspfind {

//! valid_depth on eight float lanes (all bits set where valid): no float lies in [1e30, float(1e30)).
__attribute__((target("avx2"))) inline __m256 valid_depth8(__m256 z) {
    return _mm256_and_ps(_mm256_cmp_ps(z, _mm256_setzero_ps(), _CMP_GT_OQ),
                         _mm256_cmp_ps(z, _mm256_set1_ps(1e30f), _CMP_LT_OQ));
}

//! valid_depth on four double lanes (all bits set where valid).
__attribute__((target("avx2"))) inline __m256d valid_depth4(__m256d z) {
    return _mm256_and_pd(_mm256_cmp_pd(z, _mm256_setzero_pd(), _CMP_GT_OQ),
                         _mm256_cmp_pd(z, _mm256_set1_pd(1e30), _CMP_LT_OQ));
}

}  // namespace graspfind
#endif
