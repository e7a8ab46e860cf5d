// The similarity scoring's AVX2 kernel (score.cpp keeps the scalar reference and the dispatch):
// compiled with -mavx2, and run only where avx2_enabled(). It reads and writes raw arrays only
// (no std::min, no numeric_limits, no Eigen header), so this file instantiates no inline function
// it shares with the scalar files.
#include "score_avx2.hpp"

#include "../cpu.hpp"

#include <cmath>  // M_PI

#ifdef GRASPFIND_AVX2
namespace graspfind::kernels {

// Each lane does similar_fields' and Packed::add's arithmetic (no FMA: AVX2 alone fuses nothing),
// and _mm256_min_pd(t, lo) is std::min(lo, t) (t < lo ? t : lo), max alike. k's own sums gather in
// registers and join p's at the end: a count, a min and a max, which no order changes.
std::size_t add_similar_pairs_avx2(const PackedArrays& p, std::size_t k, std::size_t m_begin, std::size_t m_end,
                                   const SimilarityBounds& s) {
    const __m256d xk = _mm256_set1_pd(p.x[k]), yk = _mm256_set1_pd(p.y[k]);
    const __m256d wk = _mm256_set1_pd(p.width[k]), ak = _mm256_set1_pd(p.angle[k]);
    const __m256d jxk = _mm256_set1_pd(p.jaw_x[k]), jyk = _mm256_set1_pd(p.jaw_y[k]);
    const __m256d r2 = _mm256_set1_pd(s.radius_px * s.radius_px), width_tol = _mm256_set1_pd(s.width_tolerance_px);
    const __m256d angle_tol = _mm256_set1_pd(s.angle_tolerance), pi = _mm256_set1_pd(M_PI);
    const __m256d sign = _mm256_set1_pd(-0.0), one = _mm256_set1_pd(1.0);
    const __m256d inf = _mm256_set1_pd(__builtin_inf()), minus_inf = _mm256_sub_pd(sign, inf);
    const __m256d lane = _mm256_setr_pd(0.0, 1.0, 2.0, 3.0);
    __m256d lo_k = inf, hi_k = minus_inf, count_k = _mm256_setzero_pd();
    std::size_t m = m_begin;
    for (; m < m_end; m += 4) {
        const __m256d in_run = _mm256_cmp_pd(lane, _mm256_set1_pd(static_cast<double>(m_end - m)), _CMP_LT_OQ);
        const __m256d x = _mm256_loadu_pd(p.x + m), y = _mm256_loadu_pd(p.y + m);
        const __m256d difference = _mm256_andnot_pd(sign, _mm256_sub_pd(ak, _mm256_loadu_pd(p.angle + m)));
        if (_mm256_movemask_pd(_mm256_andnot_pd(_mm256_cmp_pd(difference, pi, _CMP_LT_OQ), in_run)) != 0) break;
        const __m256d dx = _mm256_sub_pd(xk, x), dy = _mm256_sub_pd(yk, y);
        const __m256d near = _mm256_cmp_pd(_mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)), r2, _CMP_LE_OQ);
        const __m256d width_off = _mm256_andnot_pd(sign, _mm256_sub_pd(wk, _mm256_loadu_pd(p.width + m)));
        const __m256d d = _mm256_min_pd(_mm256_sub_pd(pi, difference), difference);  // std::min(d, pi - d)
        const __m256d similar = _mm256_and_pd(
            _mm256_and_pd(in_run, near),
            _mm256_and_pd(_mm256_cmp_pd(width_off, width_tol, _CMP_LE_OQ), _mm256_cmp_pd(d, angle_tol, _CMP_LE_OQ)));
        if (_mm256_testz_pd(similar, similar)) continue;
        // k takes in the m: (x_m - x_k) jaw_k.
        const __m256d t =
            _mm256_add_pd(_mm256_mul_pd(_mm256_sub_pd(x, xk), jxk), _mm256_mul_pd(_mm256_sub_pd(y, yk), jyk));
        lo_k = _mm256_min_pd(_mm256_blendv_pd(inf, t, similar), lo_k);
        hi_k = _mm256_max_pd(_mm256_blendv_pd(minus_inf, t, similar), hi_k);
        count_k = _mm256_add_pd(count_k, _mm256_and_pd(similar, one));
        // Each m takes in k: (x_k - x_m) jaw_m.
        const __m256d tm = _mm256_add_pd(_mm256_mul_pd(dx, _mm256_loadu_pd(p.jaw_x + m)),
                                         _mm256_mul_pd(dy, _mm256_loadu_pd(p.jaw_y + m)));
        const __m256d lo_m = _mm256_loadu_pd(p.lo + m), hi_m = _mm256_loadu_pd(p.hi + m);
        _mm256_storeu_pd(p.lo + m, _mm256_blendv_pd(lo_m, _mm256_min_pd(tm, lo_m), similar));
        _mm256_storeu_pd(p.hi + m, _mm256_blendv_pd(hi_m, _mm256_max_pd(tm, hi_m), similar));
        _mm256_storeu_pd(p.support + m, _mm256_add_pd(_mm256_loadu_pd(p.support + m), _mm256_and_pd(similar, one)));
    }
    alignas(32) double lo[4], hi[4], count[4];
    _mm256_store_pd(lo, lo_k);
    _mm256_store_pd(hi, hi_k);
    _mm256_store_pd(count, count_k);
    for (int i = 0; i < 4; ++i) {
        p.lo[k] = lo[i] < p.lo[k] ? lo[i] : p.lo[k];  // std::min(p.lo[k], lo[i])
        p.hi[k] = p.hi[k] < hi[i] ? hi[i] : p.hi[k];  // std::max(p.hi[k], hi[i])
        p.support[k] += count[i];
    }
    return m < m_end ? m : m_end;
}

}  // namespace graspfind::kernels
#endif
