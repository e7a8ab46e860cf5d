// The gradient's AVX2 kernels (gradient.cpp keeps the scalar reference and the dispatch):
// compiled with -mavx2, and run only where avx2_enabled(). They read and write raw rows only, so
// this file instantiates no inline function it shares with the scalar files.
#include "gradient_avx2.hpp"

#include "../cpu.hpp"

#ifdef GRASPFIND_AVX2
namespace graspfind::kernels {
namespace {

inline __m256d load4(const float* p) {
    return _mm256_cvtps_pd(_mm_loadu_ps(p));
}
inline __m256d load4(const double* p) {
    return _mm256_loadu_pd(p);
}

//! gradient.cpp's stencil_valid on four double or eight float lanes (all bits set where valid).
inline __m256d stencil_valid(__m256d left, __m256d right, __m256d up, __m256d down, __m256d centre) {
    return _mm256_and_pd(_mm256_and_pd(_mm256_and_pd(valid_depth4(left), valid_depth4(right)),
                                       _mm256_and_pd(valid_depth4(up), valid_depth4(down))),
                         valid_depth4(centre));
}
inline __m256 stencil_valid(__m256 left, __m256 right, __m256 up, __m256 down, __m256 centre) {
    return _mm256_and_ps(_mm256_and_ps(_mm256_and_ps(valid_depth8(left), valid_depth8(right)),
                                       _mm256_and_ps(valid_depth8(up), valid_depth8(down))),
                         valid_depth8(centre));
}

// Four pixels at a time in double, the reference's operations in the reference's order
// (no FMA is enabled, so nothing is fused), except the magnitude: sqrt(dx*dx + dy*dy) instead
// of std::hypot. That s is within 2 ulps of the true hypot (three roundings in the sum of
// squares, halved by the root, plus the root's own) and glibc's hypot within 1 ulp, so the two
// round to different floats only when a float rounding boundary (a midpoint between adjacent
// floats: the 29 bits a double keeps beyond a float's 24 read 1000...0) lies within a few ulps
// of s. Rows where some s is within 2^10 ulps of a midpoint (about one pixel in 250000), in or
// near the float subnormal range, or where the squares underflowed, go back to the reference
// whole (the result c0), so every plane is the reference's to the bit.
template <typename T>
int gradient_row_4(const T* above, const T* row, const T* below, int c0, int c1, float* gx, float* gy, float* mag) {
    const __m256d zero = _mm256_setzero_pd(), half = _mm256_set1_pd(0.5);
    const __m256d tiny = _mm256_set1_pd(0x1p-120);
    const __m256i beyond_float = _mm256_set1_epi64x(0x1FFFFFFF);
    const __m256i midpoint = _mm256_set1_epi64x(0x10000000 - 1024), window = _mm256_set1_epi64x(2048);
    const __m256i minus_one = _mm256_set1_epi64x(-1);
    int fixup = 0;
    int c = c0;
    for (; c + 4 <= c1; c += 4) {
        const __m256d left = load4(row + c - 1), right = load4(row + c + 1);
        const __m256d up = load4(above + c), down = load4(below + c), centre = load4(row + c);
        const __m256d ok = stencil_valid(left, right, up, down, centre);
        const __m256d dx = _mm256_mul_pd(_mm256_sub_pd(right, left), half);  // exactly (right - left) / 2
        const __m256d dy = _mm256_mul_pd(_mm256_sub_pd(up, down), half);
        _mm_storeu_ps(gx + c, _mm256_cvtpd_ps(_mm256_and_pd(dx, ok)));
        _mm_storeu_ps(gy + c, _mm256_cvtpd_ps(_mm256_and_pd(dy, ok)));
        if (!mag) continue;
        const __m256d s = _mm256_sqrt_pd(_mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)));
        // |beyond-float bits - 1000...0| <= 1024, as 0 <= bits - (midpoint - 1024) <= 2048.
        const __m256i t = _mm256_sub_epi64(_mm256_and_si256(_mm256_castpd_si256(s), beyond_float), midpoint);
        const __m256i outside = _mm256_or_si256(_mm256_cmpgt_epi64(t, window), _mm256_cmpgt_epi64(minus_one, t));
        const __m256d near = _mm256_andnot_pd(_mm256_castsi256_pd(outside), _mm256_castsi256_pd(minus_one));
        const __m256d nonzero =
            _mm256_or_pd(_mm256_cmp_pd(dx, zero, _CMP_NEQ_UQ), _mm256_cmp_pd(dy, zero, _CMP_NEQ_UQ));
        const __m256d small = _mm256_and_pd(_mm256_cmp_pd(s, tiny, _CMP_LT_OQ), nonzero);
        fixup |= _mm256_movemask_pd(_mm256_and_pd(ok, _mm256_or_pd(near, small)));
        _mm_storeu_ps(mag + c, _mm256_cvtpd_ps(_mm256_and_pd(s, ok)));
    }
    return fixup ? c0 : c;
}

// Without a magnitude, float rows go eight pixels at a time in float, and give the reference's
// bits with no check. float(r - l) is the exact difference rounded once, and so is the
// reference's float((double(r) - double(l)) / 2) up to the halving: rounding the difference to
// double first is harmless, as 53 >= 2 * 24 + 2 bits (Figueroa's theorem on double rounding).
// Halving commutes with rounding to float away from the subnormals, and a half difference
// below 2^-126 comes from two floats under 2^-101 whose difference, under 2^-125 on a grid of
// 2^-149 or finer, is itself a float: both sides round the same exact half.
int gradient_row_8(const float* above, const float* row, const float* below, int c0, int c1, float* gx, float* gy) {
    const __m256 half = _mm256_set1_ps(0.5f);
    int c = c0;
    for (; c + 8 <= c1; c += 8) {
        const __m256 left = _mm256_loadu_ps(row + c - 1), right = _mm256_loadu_ps(row + c + 1);
        const __m256 up = _mm256_loadu_ps(above + c), down = _mm256_loadu_ps(below + c);
        const __m256 ok = stencil_valid(left, right, up, down, _mm256_loadu_ps(row + c));
        const __m256 dx = _mm256_mul_ps(_mm256_sub_ps(right, left), half);
        const __m256 dy = _mm256_mul_ps(_mm256_sub_ps(up, down), half);
        _mm256_storeu_ps(gx + c, _mm256_and_ps(dx, ok));
        _mm256_storeu_ps(gy + c, _mm256_and_ps(dy, ok));
    }
    return c;
}

// The AVX2 operations edge_candidates needs, for eight floats or four doubles.
template <typename T>
struct Lanes;
template <>
struct Lanes<float> {
    using V = __m256;
    static constexpr int kWidth = 8;
    static V set(float x) { return _mm256_set1_ps(x); }
    static V load(const float* p) { return _mm256_loadu_ps(p); }
    static V sub(V a, V b) { return _mm256_sub_ps(a, b); }
    static V add(V a, V b) { return _mm256_add_ps(a, b); }
    static V mul(V a, V b) { return _mm256_mul_ps(a, b); }
    static V both(V a, V b) { return _mm256_and_ps(a, b); }
    static V not_below(V a, V b) { return _mm256_cmp_ps(a, b, _CMP_NLT_UQ); }
    static V at_least(V a, V b) { return _mm256_cmp_ps(a, b, _CMP_GE_OQ); }
    static unsigned bits(V m) { return static_cast<unsigned>(_mm256_movemask_ps(m)); }
};
template <>
struct Lanes<double> {
    using V = __m256d;
    static constexpr int kWidth = 4;
    static V set(double x) { return _mm256_set1_pd(x); }
    static V load(const double* p) { return _mm256_loadu_pd(p); }
    static V sub(V a, V b) { return _mm256_sub_pd(a, b); }
    static V add(V a, V b) { return _mm256_add_pd(a, b); }
    static V mul(V a, V b) { return _mm256_mul_pd(a, b); }
    static V both(V a, V b) { return _mm256_and_pd(a, b); }
    static V not_below(V a, V b) { return _mm256_cmp_pd(a, b, _CMP_NLT_UQ); }
    static V at_least(V a, V b) { return _mm256_cmp_pd(a, b, _CMP_GE_OQ); }
    static unsigned bits(V m) { return static_cast<unsigned>(_mm256_movemask_pd(m)); }
};

// A register of pixels at a time, gradient.cpp's edges_in_row_scalar arithmetic and bounds in T.
template <typename T>
EdgeCandidates edge_candidates(const T* above, const T* row, const T* below, int c0, int c1, T maybe_bound,
                               T certain_bound, EdgeCandidate* out) {
    using L = Lanes<T>;
    const typename L::V maybe = L::set(maybe_bound), certain = L::set(certain_bound);
    int count = 0;
    int c = c0;
    for (; c + L::kWidth <= c1; c += L::kWidth) {
        const typename L::V left = L::load(row + c - 1), right = L::load(row + c + 1);
        const typename L::V up = L::load(above + c), down = L::load(below + c);
        const typename L::V a = L::sub(right, left), b = L::sub(up, down);
        const typename L::V q = L::add(L::mul(a, a), L::mul(b, b));
        unsigned lanes = L::bits(L::not_below(q, maybe));
        if (lanes == 0) continue;
        const typename L::V valid = stencil_valid(left, right, up, down, L::load(row + c));
        const unsigned sure = L::bits(L::both(L::at_least(q, certain), valid));
        for (; lanes != 0; lanes &= lanes - 1) {
            const int lane = __builtin_ctz(lanes);
            out[count++] = {c + lane, (sure >> lane & 1u) != 0};
        }
    }
    return {c, count};
}

}  // namespace

int gradient_row_avx2(const float* above, const float* row, const float* below, int c0, int c1, float* gx, float* gy,
                      float* mag) {
    return mag ? gradient_row_4(above, row, below, c0, c1, gx, gy, mag)
               : gradient_row_8(above, row, below, c0, c1, gx, gy);
}

int gradient_row_avx2(const double* above, const double* row, const double* below, int c0, int c1, float* gx, float* gy,
                      float* mag) {
    return gradient_row_4(above, row, below, c0, c1, gx, gy, mag);
}

namespace {

inline __m256 absolute(__m256 x) {
    return _mm256_andnot_ps(_mm256_set1_ps(-0.0f), x);
}

// The rise from `before` to `after` where both are valid depths, 0 where not.
inline __m256 readable_rise(__m256 before, __m256 after) {
    return _mm256_and_ps(_mm256_sub_ps(after, before), _mm256_and_ps(valid_depth8(before), valid_depth8(after)));
}

// gradient.cpp's rise_past_sides on eight lanes.
inline __m256 rise_past_sides(__m256 rise, __m256 side_before, __m256 side_after) {
    const __m256 magnitude = absolute(rise);
    const __m256 slope = _mm256_max_ps(absolute(side_before), absolute(side_after));
    const __m256 past = _mm256_max_ps(_mm256_sub_ps(magnitude, slope), _mm256_setzero_ps());
    return _mm256_add_ps(past, _mm256_mul_ps(_mm256_set1_ps(1e-5f), _mm256_add_ps(magnitude, slope)));
}

}  // namespace

EdgeCandidates blended_candidates_avx2(const BlendedRows& rows, int half_span, int c0, int c1, float least,
                                       float noise_scale, int* out) {
    using L = Lanes<float>;
    const int h = half_span;
    const L::V bound = L::set(least), scale = L::set(noise_scale), margin = L::set(0.99f);
    int count = 0;
    int c = c0;
    for (; c + L::kWidth <= c1; c += L::kWidth) {
        const L::V left = L::load(rows.row + c - h), right = L::load(rows.row + c + h);
        const L::V up = L::load(rows.above + c), down = L::load(rows.below + c);
        const L::V a = L::sub(right, left), b = L::sub(down, up);
        const L::V q = L::add(L::mul(a, a), L::mul(b, b));
        unsigned lanes = L::bits(L::at_least(q, bound));
        if (lanes == 0) continue;
        const L::V z = L::load(rows.row + c), noise = L::mul(L::mul(scale, z), z);
        const L::V floor = _mm256_max_ps(bound, L::mul(L::mul(margin, noise), noise));
        const L::V x = rise_past_sides(a, readable_rise(L::load(rows.row + c - 3 * h), left),
                                       readable_rise(right, L::load(rows.row + c + 3 * h)));
        const L::V y = rise_past_sides(b, readable_rise(L::load(rows.far_above + c), up),
                                       readable_rise(down, L::load(rows.far_below + c)));
        lanes &= L::bits(L::both(L::both(L::at_least(q, floor), L::at_least(L::add(L::mul(x, x), L::mul(y, y)), floor)),
                                 stencil_valid(left, right, up, down, z)));
        for (; lanes != 0; lanes &= lanes - 1) out[count++] = c + __builtin_ctz(lanes);
    }
    return {c, count};
}

EdgeCandidates edge_candidates_avx2(const float* above, const float* row, const float* below, int c0, int c1,
                                    float maybe, float certain, EdgeCandidate* out) {
    return edge_candidates(above, row, below, c0, c1, maybe, certain, out);
}

EdgeCandidates edge_candidates_avx2(const double* above, const double* row, const double* below, int c0, int c1,
                                    double maybe, double certain, EdgeCandidate* out) {
    return edge_candidates(above, row, below, c0, c1, maybe, certain, out);
}

ExponentBits exponent_range_16_avx2(const float* gx, const float* gy, std::ptrdiff_t row_bytes, int rows) {
    const __m256i exponent = _mm256_set1_epi32(0x7F800000), magnitude = _mm256_set1_epi32(0x7FFFFFFF);
    const __m256i zero = _mm256_setzero_si256();
    __m256i largest = zero, smallest = _mm256_set1_epi32(-1), unusual = zero;
    const float* planes[2] = {gx, gy};  // an array, not an initializer_list: no inline function shared
    for (int r = 0; r < rows; ++r) {
        for (const float* plane : planes) {
            const auto* row = reinterpret_cast<const unsigned char*>(plane) + r * row_bytes;
            for (int half = 0; half < 2; ++half) {
                const __m256i bits = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(row) + half);
                const __m256i e = _mm256_and_si256(bits, exponent);
                const __m256i nonzero = _mm256_xor_si256(_mm256_cmpeq_epi32(_mm256_and_si256(bits, magnitude), zero),
                                                         _mm256_set1_epi32(-1));
                const __m256i e_zero = _mm256_cmpeq_epi32(e, zero);
                unusual = _mm256_or_si256(
                    unusual, _mm256_and_si256(nonzero, _mm256_or_si256(e_zero, _mm256_cmpeq_epi32(e, exponent))));
                largest = _mm256_max_epu32(largest, e);  // a zero's e is 0: no bound
                // Zeros and subnormals (e = 0) give no lower bound: all ones instead.
                smallest = _mm256_min_epu32(smallest, _mm256_or_si256(e, e_zero));
            }
        }
    }
    alignas(32) std::uint32_t hi[8], lo[8], odd[8];
    _mm256_store_si256(reinterpret_cast<__m256i*>(hi), largest);
    _mm256_store_si256(reinterpret_cast<__m256i*>(lo), smallest);
    _mm256_store_si256(reinterpret_cast<__m256i*>(odd), unusual);
    ExponentBits range{0, 0xFFFFFFFFu, false};
    for (int i = 0; i < 8; ++i) {
        range.largest = hi[i] > range.largest ? hi[i] : range.largest;
        range.smallest = lo[i] < range.smallest ? lo[i] : range.smallest;
        range.unusual = range.unusual || odd[i] != 0;
    }
    return range;
}

}  // namespace graspfind::kernels
#endif
