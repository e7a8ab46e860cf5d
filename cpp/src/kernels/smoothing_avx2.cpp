// The smoothing's AVX2 kernel (conditioning.cpp keeps the scalar reference and the dispatch):
// compiled with -mavx2, and run only where avx2_enabled(). It reads and writes raw arrays only,
// so this file instantiates no inline function it shares with the scalar files.
#include "smoothing_avx2.hpp"

#include "../cpu.hpp"

#ifdef GRASPFIND_AVX2
namespace graspfind::kernels {

int units_row_avx2(const float* row, std::int32_t* units, int cols, float per_metre, float most, int& holes) {
    const __m256 scale = _mm256_set1_ps(per_metre), half = _mm256_set1_ps(0.5f), top = _mm256_set1_ps(most);
    const __m256 zero = _mm256_setzero_ps(), one = _mm256_set1_ps(1.0f);
    int c = 0;
    for (; c + 8 <= cols; c += 8) {
        const __m256 x = _mm256_add_ps(_mm256_mul_ps(_mm256_loadu_ps(row + c), scale), half);
        // _mm256_min_ps(a, b) is a < b ? a : b, b where either is NaN: so (most, x) is
        // std::min(x, most), NaN kept, and (x, 0) std::max(0, x), NaN to 0.
        const __m256 v = _mm256_max_ps(_mm256_min_ps(top, x), zero);
        _mm256_storeu_si256(reinterpret_cast<__m256i*>(units + c), _mm256_cvttps_epi32(v));
        holes += __builtin_popcount(static_cast<unsigned>(_mm256_movemask_ps(_mm256_cmp_ps(v, one, _CMP_LT_OQ))));
    }
    return c;
}

int move_column_sums_avx2(std::int32_t* sum, std::int32_t* count, const std::int32_t* entering,
                          const std::int32_t* leaving, int cols) {
    const __m256i zero = _mm256_setzero_si256();
    int c = 0;
    for (; c + 8 <= cols; c += 8) {
        const __m256i e = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(entering + c));
        const __m256i l = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(leaving + c));
        auto* s = reinterpret_cast<__m256i*>(sum + c);
        auto* n = reinterpret_cast<__m256i*>(count + c);
        _mm256_storeu_si256(s, _mm256_add_epi32(_mm256_loadu_si256(s), _mm256_sub_epi32(e, l)));
        // A comparison's lane is -1 where true: (e > 0) - (l > 0) is mask(l) - mask(e).
        const __m256i had = _mm256_cmpgt_epi32(l, zero), has = _mm256_cmpgt_epi32(e, zero);
        _mm256_storeu_si256(n, _mm256_add_epi32(_mm256_loadu_si256(n), _mm256_sub_epi32(had, has)));
    }
    return c;
}

namespace {

// Whether the column counts of eight windows `width` wide from `count` (width + 7 of them) are all
// `width`: every window full, so that none needs its count summed (a row with a hole has few
// columns beside it; a D435's band puts one in every row).
inline bool columns_full(const std::int32_t* count, int width) {
    const __m256i side = _mm256_set1_epi32(width);
    __m256i all = _mm256_set1_epi32(-1);
    for (int k = 0;; k += 8) {
        const int at = k < width - 1 ? k : width - 1;  // the last eight end at width + 6
        const __m256i c = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(count + at));
        all = _mm256_and_si256(all, _mm256_cmpeq_epi32(c, side));
        if (at == width - 1) break;
    }
    return _mm256_movemask_ps(_mm256_castsi256_ps(all)) == 0xFF;
}

// Each lane does blend_row's arithmetic in its order: the window's int32 sums (exact), the mean
// by the full window's multiply or the counted division, then w * mean + (1 - w) * z with w = 1
// or 0 (the product of three 0/1 factors is their AND); _mm256_max_ps(n, 1) is std::max(n, 1.0f)
// (n is never NaN). A block whose windows are all full (columns_full) takes the multiply without
// its counts summed; the division only where a lane's window is not full. kSide as blend_row's.
template <int kSide>
int blend_row_sides(float* row, const std::int32_t* sum, const std::int32_t* count, const std::uint8_t* keep, int cols,
                    int side, float unit) {
    const int width = kSide > 0 ? kSide : side;
    const __m256 zero = _mm256_setzero_ps(), one = _mm256_set1_ps(1.0f), half = _mm256_set1_ps(0.5f);
    const __m256 unit8 = _mm256_set1_ps(unit);
    const __m256 full_scale = _mm256_set1_ps(unit / static_cast<float>(side * side)), full = _mm256_set1_ps(1.0f);
    const __m256i side_squared = _mm256_set1_epi32(side * side);
    int c = 0;
    for (; c + 8 <= cols; c += 8) {
        __m256i window_sum = _mm256_setzero_si256();
        for (int k = 0; k < width; ++k) {
            window_sum =
                _mm256_add_epi32(window_sum, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(sum + c + k)));
        }
        const __m256 s = _mm256_cvtepi32_ps(window_sum);
        __m256 n = full, mean = _mm256_mul_ps(s, full_scale);
        if (count && !columns_full(count + c, width)) {
            __m256i window_count = _mm256_setzero_si256();
            for (int k = 0; k < width; ++k) {
                window_count =
                    _mm256_add_epi32(window_count, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(count + c + k)));
            }
            n = _mm256_cvtepi32_ps(window_count);
            const __m256i full_lanes = _mm256_cmpeq_epi32(window_count, side_squared);
            if (_mm256_movemask_ps(_mm256_castsi256_ps(full_lanes)) != 0xFF) {  // a lane beside a hole
                const __m256 counted = _mm256_div_ps(_mm256_mul_ps(s, unit8), _mm256_max_ps(n, one));
                mean = _mm256_blendv_ps(counted, mean, _mm256_castsi256_ps(full_lanes));
            }
        }
        const __m256 z = _mm256_loadu_ps(row + c);
        const __m128i keep8 = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(keep + c));
        const __m256 kept =
            _mm256_castsi256_ps(_mm256_cmpeq_epi32(_mm256_cvtepu8_epi32(keep8), _mm256_setzero_si256()));
        const __m256 takes =
            _mm256_and_ps(_mm256_and_ps(_mm256_cmp_ps(z, zero, _CMP_GT_OQ), kept), _mm256_cmp_ps(n, half, _CMP_GT_OQ));
        const __m256 w = _mm256_and_ps(takes, one);
        _mm256_storeu_ps(row + c, _mm256_add_ps(_mm256_mul_ps(w, mean), _mm256_mul_ps(_mm256_sub_ps(one, w), z)));
    }
    return c;
}

}  // namespace

int blend_row_avx2(float* row, const std::int32_t* sum, const std::int32_t* count, const std::uint8_t* keep, int cols,
                   int side, float unit) {
    // 7: conditioning.hpp's 2 * kSmoothingRadiusPx + 1, the side every frame is smoothed with.
    return side == 7 ? blend_row_sides<7>(row, sum, count, keep, cols, side, unit)
                     : blend_row_sides<0>(row, sum, count, keep, cols, side, unit);
}

}  // namespace graspfind::kernels
#endif
