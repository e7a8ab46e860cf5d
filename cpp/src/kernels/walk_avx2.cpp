// The walk's AVX2 kernel (walk.cpp keeps the scalar reference and the dispatch): compiled with
// -mavx2, and run only where avx2_enabled(). It calls none of the scalar files' inline functions
// (valid_depth, round_to_int, std::abs): a copy compiled here could be the one the linker keeps.
#include "walk_avx2.hpp"

#include "../cpu.hpp"

#include <cstdint>

#ifdef GRASPFIND_AVX2
namespace graspfind::kernels {
namespace {

// The running total t (in every lane) and x's lanes added to it in order, each lane holding the
// sum of those before it: [t, t + x0, (t + x0) + x1, ((t + x0) + x1) + x2], each rounded as the
// scalar loop's `+=` rounds it (a lane adds an exact +0.0 where it must not add yet). Its last
// lane plus x3 is the next total (total_after).
inline __m256d running_sums(__m256d t, __m256d x) {
    const __m256d from_1 = _mm256_castsi256_pd(_mm256_setr_epi64x(0, -1, -1, -1));
    const __m256d from_2 = _mm256_castsi256_pd(_mm256_setr_epi64x(0, 0, -1, -1));
    const __m256d from_3 = _mm256_castsi256_pd(_mm256_setr_epi64x(0, 0, 0, -1));
    t = _mm256_add_pd(t, _mm256_and_pd(_mm256_permute4x64_pd(x, 0x00), from_1));
    t = _mm256_add_pd(t, _mm256_and_pd(_mm256_permute4x64_pd(x, 0x55), from_2));
    return _mm256_add_pd(t, _mm256_and_pd(_mm256_permute4x64_pd(x, 0xAA), from_3));
}

// The total after all four lanes, in every lane: the exclusive sums' last lane plus x3.
inline __m256d total_after(__m256d sums, __m256d x) {
    return _mm256_permute4x64_pd(_mm256_add_pd(sums, x), 0xFF);
}

// round_to_int on four lanes, as doubles (whole numbers, exact): the same truncation (rounding
// toward zero is the int cast's, below 2^31) and fraction, the correction added in double.
inline __m256d round_to_int4(__m256d x) {
    const __m256d truncated = _mm256_round_pd(x, _MM_FROUND_TO_ZERO | _MM_FROUND_NO_EXC);
    const __m256d fraction = _mm256_sub_pd(x, truncated), one = _mm256_set1_pd(1.0);
    const __m256d up = _mm256_and_pd(_mm256_cmp_pd(fraction, _mm256_set1_pd(0.5), _CMP_GE_OQ), one);
    const __m256d down = _mm256_and_pd(_mm256_cmp_pd(fraction, _mm256_set1_pd(-0.5), _CMP_LE_OQ), one);
    return _mm256_sub_pd(_mm256_add_pd(truncated, up), down);
}

//! walk.hpp's round_to_int on one value, by round_to_int4 (whole and under 2^31: the cast is exact).
inline int round_to_int1(double x) {
    return static_cast<int>(_mm256_cvtsd_f64(round_to_int4(_mm256_set1_pd(x))));
}

// Four steps at a time, with every step inside the image and float rows whose element offsets
// from the data pointer fit an int. A step's fit is the scalar loop's: the fit of all the steps
// before it, each of which stayed on the surface (else the walk ended there), so its sums are the
// running sums of the steps before it in the block, each in the scalar order. Each lane then does
// the scalar arithmetic, operation for operation (no FMA: AVX2 alone fuses nothing), and the first
// lane that leaves the surface decides as the scalar loop would. One function of some 70 lines:
// the broadcast constants and the four running sums stay in registers across the loop, and the
// end-of-walk block after it runs once a walk.
template <bool kAlongU>
WalkEnd walk_avx2(const DepthView& depth, const Walk& w, Fall& fell) {
    const auto* base = static_cast<const float*>(depth.data);
    const __m256d row_floats = _mm256_set1_pd(static_cast<double>(depth.row_stride / 4));
    const __m256d c = _mm256_set1_pd(w.c), r = _mm256_set1_pd(w.r);
    const __m256d su = _mm256_set1_pd(w.su), sv = _mm256_set1_pd(w.sv), step_px = _mm256_set1_pd(w.step_px);
    const __m256d last_step = _mm256_set1_pd(w.max_steps + 1), max_steps = _mm256_set1_pd(w.max_steps);
    const __m256d tolerance = _mm256_set1_pd(w.tolerance_m), one = _mm256_set1_pd(1.0), two = _mm256_set1_pd(2.0);
    const __m256d zero = _mm256_setzero_pd();
    const __m256d sign = _mm256_set1_pd(-0.0);
    // The fit after p1 alone: n = 1, sum s = 0, sum w = 1 / z1, sum s^2 = 0, sum s w = 0.
    __m256d sum_s = zero, sum_w = _mm256_set1_pd(1.0 / w.z1), sum_ss = zero, sum_sw = zero;
    __m256d k = _mm256_setr_pd(1.0, 2.0, 3.0, 4.0);
    for (int k0 = 1; k0 <= w.max_steps + 1; k0 += 4, k = _mm256_add_pd(k, _mm256_set1_pd(4.0))) {
        // No lane past the last step reads: those past it repeat it (the last step always ends the walk).
        const __m256d k_read = _mm256_min_pd(k, last_step);
        // The dominant axis (kAlongU: u) moves by exactly +-1 a step: a whole number, no rounding.
        // walk.hpp's pixel_at: the offset rounded, then added to the start (a mirrored walk's pixels).
        const __m256d u_off = _mm256_mul_pd(su, k_read), v_off = _mm256_mul_pd(sv, k_read);
        const __m256d u = _mm256_add_pd(c, kAlongU ? u_off : round_to_int4(u_off));
        const __m256d v = _mm256_add_pd(r, kAlongU ? round_to_int4(v_off) : v_off);
        // v row_floats + u in double is exact (under 2^31), and cheaper than an int multiply.
        const __m128i offset = _mm256_cvttpd_epi32(_mm256_add_pd(_mm256_mul_pd(v, row_floats), u));
        const __m256d z = _mm256_cvtps_pd(_mm_i32gather_ps(base, offset, 4));
        const __m256d valid = valid_depth4(z);
        const __m256d s = _mm256_mul_pd(k, step_px);
        const __m256d inverse = _mm256_div_pd(one, z);
        const __m256d ss = _mm256_mul_pd(s, s), sw = _mm256_mul_pd(s, inverse);
        // Each lane's fit: the steps before it (the count n is k, exactly).
        const __m256d fs = running_sums(sum_s, s), fw = running_sums(sum_w, inverse);
        const __m256d fss = running_sums(sum_ss, ss), fsw = running_sums(sum_sw, sw);
        const __m256d det = _mm256_sub_pd(_mm256_mul_pd(k, fss), _mm256_mul_pd(fs, fs));
        const __m256d b = _mm256_div_pd(_mm256_sub_pd(_mm256_mul_pd(k, fsw), _mm256_mul_pd(fs, fw)), det);
        const __m256d a = _mm256_div_pd(_mm256_sub_pd(fw, _mm256_mul_pd(b, fs)), k);
        __m256d predicted = _mm256_div_pd(one, _mm256_add_pd(a, _mm256_mul_pd(b, s)));
        // A single point, or no spread in s: the line is the mean inverse depth, n / sum w.
        const __m256d single = _mm256_or_pd(_mm256_cmp_pd(k, two, _CMP_LT_OQ), _mm256_cmp_pd(det, zero, _CMP_LE_OQ));
        if (!_mm256_testz_pd(single, single)) {
            predicted = _mm256_blendv_pd(predicted, _mm256_div_pd(k, fw), single);
        }
        const __m256d off = _mm256_andnot_pd(sign, _mm256_sub_pd(z, predicted));
        const __m256d on_surface = _mm256_cmp_pd(off, tolerance, _CMP_LE_OQ);
        const __m256d goes_on =
            _mm256_and_pd(_mm256_and_pd(valid, on_surface), _mm256_cmp_pd(k, max_steps, _CMP_LE_OQ));
        const int go = _mm256_movemask_pd(goes_on);
        if (go == 0xF) {
            sum_s = total_after(fs, s);
            sum_w = total_after(fw, inverse);
            sum_ss = total_after(fss, ss);
            sum_sw = total_after(fsw, sw);
            continue;
        }
        // The first lane that does not go on ends the walk, as in the scalar loop.
        const int lane = __builtin_ctz(static_cast<unsigned>(~go));
        alignas(32) double zs[4], ps[4];
        alignas(16) std::int32_t us[4], vs[4];
        _mm256_store_pd(zs, z);
        _mm256_store_pd(ps, predicted);
        _mm_store_si128(reinterpret_cast<__m128i*>(us), _mm256_cvttpd_epi32(u));
        _mm_store_si128(reinterpret_cast<__m128i*>(vs), _mm256_cvttpd_epi32(v));
        const int step = k0 + lane;
        // The lane's own tests (valid_depth, |z - predicted| <= tolerance) read from their masks.
        if ((_mm256_movemask_pd(valid) >> lane & 1) == 0) return WalkEnd::hole;
        if (_mm256_movemask_pd(on_surface) >> lane & 1) return WalkEnd::too_long;  // on past the maximum opening
        if (zs[lane] < ps[lane]) return WalkEnd::in_front;
        fell = {step, us[lane], vs[lane], w.c, w.r};
        if (step > 1) {
            fell.last_u = lane > 0 ? us[lane - 1] : w.c + round_to_int1(w.su * (step - 1));
            fell.last_v = lane > 0 ? vs[lane - 1] : w.r + round_to_int1(w.sv * (step - 1));
        }
        return WalkEnd::fell;
    }
    return WalkEnd::too_long;
}

}  // namespace

WalkEnd walk_along_u_avx2(const DepthView& depth, const Walk& w, Fall& fell) {
    return walk_avx2<true>(depth, w, fell);
}

WalkEnd walk_along_v_avx2(const DepthView& depth, const Walk& w, Fall& fell) {
    return walk_avx2<false>(depth, w, fell);
}

}  // namespace graspfind::kernels
#endif
