#include "graspfind/gradient.hpp"

#include <cmath>
#include <cstdint>
#include <cstring>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

namespace graspfind {
namespace {

// The reference arithmetic, one pixel: the stencil in double, hypot in double, each result
// rounded once to float. Every path below gives exactly these floats.
inline void reference_pixel(double left, double right, double up, double down, double centre, float& gx, float& gy,
                            float& mag) {
    // NaN fails every comparison, so valid_depth rejects it with 0, inf and negatives.
    if (!(valid_depth(left) && valid_depth(right) && valid_depth(up) && valid_depth(down) && valid_depth(centre))) {
        gx = gy = mag = 0.0f;
        return;
    }
    const double dx = (right - left) / 2.0;
    const double dy = (up - down) / 2.0;
    gx = static_cast<float>(dx);
    gy = static_cast<float>(dy);
    mag = static_cast<float>(std::hypot(dx, dy));
}

// Any byte strides: the reference, pixel by pixel.
template <typename T>
void gradient_strided(const DepthView& depth, Gradient& g) {
    const auto* base = static_cast<const unsigned char*>(depth.data);
    auto at = [&](int r, int c) -> double {
        T v;
        std::memcpy(&v, base + r * depth.row_stride + c * depth.col_stride, sizeof(T));
        return static_cast<double>(v);
    };
    for (int r = 1; r + 1 < depth.rows; ++r) {
        float* gx = g.gx.ptr<float>(r);
        float* gy = g.gy.ptr<float>(r);
        float* mag = g.magnitude.ptr<float>(r);
        for (int c = 1; c + 1 < depth.cols; ++c) {
            reference_pixel(at(r, c - 1), at(r, c + 1), at(r - 1, c), at(r + 1, c), at(r, c), gx[c], gy[c], mag[c]);
        }
    }
}

// One row of a view whose rows are contiguous arrays of T, pixel by pixel.
template <typename T>
void gradient_row_scalar(const T* above, const T* row, const T* below, int begin, int end, float* gx, float* gy,
                         float* mag) {
    for (int c = begin; c < end; ++c) {
        reference_pixel(static_cast<double>(row[c - 1]), static_cast<double>(row[c + 1]), static_cast<double>(above[c]),
                        static_cast<double>(below[c]), static_cast<double>(row[c]), gx[c], gy[c], mag[c]);
    }
}

template <typename T>
void gradient_rows_scalar(const DepthView& depth, Gradient& g) {
    const auto* base = static_cast<const unsigned char*>(depth.data);
    for (int r = 1; r + 1 < depth.rows; ++r) {
        gradient_row_scalar(reinterpret_cast<const T*>(base + (r - 1) * depth.row_stride),
                            reinterpret_cast<const T*>(base + r * depth.row_stride),
                            reinterpret_cast<const T*>(base + (r + 1) * depth.row_stride), 1, depth.cols - 1,
                            g.gx.ptr<float>(r), g.gy.ptr<float>(r), g.magnitude.ptr<float>(r));
    }
}

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define GRASPFIND_GRADIENT_AVX2 1

// Four pixels at a time in double, the reference's operations in the reference's order
// (no FMA is enabled, so nothing is fused), except the magnitude: sqrt(dx*dx + dy*dy) instead
// of std::hypot. That s is within 2 ulps of the true hypot (three roundings in the sum of
// squares, halved by the root, plus the root's own) and glibc's hypot within 1 ulp, so the two
// round to different floats only when a float rounding boundary (a midpoint between adjacent
// floats: the 29 bits a double keeps beyond a float's 24 read 1000...0) lies within a few ulps
// of s. Rows where some s is within 2^10 ulps of a midpoint (about one pixel in 250000), in or
// near the float subnormal range, or where the squares underflowed, are recomputed with the
// reference, so every plane is the reference's to the bit.
__attribute__((target("avx2"))) inline __m256d load4(const float* p) {
    return _mm256_cvtps_pd(_mm_loadu_ps(p));
}
__attribute__((target("avx2"))) inline __m256d load4(const double* p) {
    return _mm256_loadu_pd(p);
}

//! valid_depth on four lanes: z > 0 and z < 1e30, false for NaN.
__attribute__((target("avx2"))) inline __m256d valid4(__m256d z) {
    return _mm256_and_pd(_mm256_cmp_pd(z, _mm256_setzero_pd(), _CMP_GT_OQ),
                         _mm256_cmp_pd(z, _mm256_set1_pd(1e30), _CMP_LT_OQ));
}

template <typename T>
__attribute__((target("avx2"))) void gradient_rows_avx2(const DepthView& depth, Gradient& g) {
    const auto* base = static_cast<const unsigned char*>(depth.data);
    const int cols = depth.cols;
    const __m256d zero = _mm256_setzero_pd(), half = _mm256_set1_pd(0.5);
    const __m256d tiny = _mm256_set1_pd(0x1p-120);
    const __m256i beyond_float = _mm256_set1_epi64x(0x1FFFFFFF);
    const __m256i midpoint = _mm256_set1_epi64x(0x10000000 - 1024), window = _mm256_set1_epi64x(2048);
    const __m256i minus_one = _mm256_set1_epi64x(-1);
    for (int r = 1; r + 1 < depth.rows; ++r) {
        const T* above = reinterpret_cast<const T*>(base + (r - 1) * depth.row_stride);
        const T* row = reinterpret_cast<const T*>(base + r * depth.row_stride);
        const T* below = reinterpret_cast<const T*>(base + (r + 1) * depth.row_stride);
        float* gx = g.gx.ptr<float>(r);
        float* gy = g.gy.ptr<float>(r);
        float* mag = g.magnitude.ptr<float>(r);
        int fixup = 0;
        int c = 1;
        for (; c + 4 <= cols - 1; c += 4) {
            const __m256d left = load4(row + c - 1), right = load4(row + c + 1);
            const __m256d up = load4(above + c), down = load4(below + c), centre = load4(row + c);
            const __m256d ok = _mm256_and_pd(
                _mm256_and_pd(_mm256_and_pd(valid4(left), valid4(right)), _mm256_and_pd(valid4(up), valid4(down))),
                valid4(centre));
            const __m256d dx = _mm256_mul_pd(_mm256_sub_pd(right, left), half);  // exactly (right - left) / 2
            const __m256d dy = _mm256_mul_pd(_mm256_sub_pd(up, down), half);
            const __m256d s = _mm256_sqrt_pd(_mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)));
            // |beyond-float bits - 1000...0| <= 1024, as 0 <= bits - (midpoint - 1024) <= 2048.
            const __m256i t = _mm256_sub_epi64(_mm256_and_si256(_mm256_castpd_si256(s), beyond_float), midpoint);
            const __m256i outside = _mm256_or_si256(_mm256_cmpgt_epi64(t, window), _mm256_cmpgt_epi64(minus_one, t));
            const __m256d near = _mm256_andnot_pd(_mm256_castsi256_pd(outside), _mm256_castsi256_pd(minus_one));
            const __m256d nonzero =
                _mm256_or_pd(_mm256_cmp_pd(dx, zero, _CMP_NEQ_UQ), _mm256_cmp_pd(dy, zero, _CMP_NEQ_UQ));
            const __m256d small = _mm256_and_pd(_mm256_cmp_pd(s, tiny, _CMP_LT_OQ), nonzero);
            fixup |= _mm256_movemask_pd(_mm256_and_pd(ok, _mm256_or_pd(near, small)));
            _mm_storeu_ps(gx + c, _mm256_cvtpd_ps(_mm256_and_pd(dx, ok)));
            _mm_storeu_ps(gy + c, _mm256_cvtpd_ps(_mm256_and_pd(dy, ok)));
            _mm_storeu_ps(mag + c, _mm256_cvtpd_ps(_mm256_and_pd(s, ok)));
        }
        gradient_row_scalar(above, row, below, fixup ? 1 : c, cols - 1, gx, gy, mag);
    }
}

bool have_avx2() {
    static const bool yes = __builtin_cpu_supports("avx2");
    return yes;
}
#endif

template <typename T>
void gradient_contiguous(const DepthView& depth, Gradient& g) {
#ifdef GRASPFIND_GRADIENT_AVX2
    if (have_avx2()) return gradient_rows_avx2<T>(depth, g);
#endif
    gradient_rows_scalar<T>(depth, g);
}

// Rows are arrays of the element type, suitably aligned, so they can be read through pointers.
bool rows_are_contiguous(const DepthView& depth) {
    const std::ptrdiff_t size = depth.type == DepthType::float32 ? 4 : 8;
    const auto address = reinterpret_cast<std::uintptr_t>(depth.data);
    return depth.col_stride == size && depth.row_stride % size == 0 && address % static_cast<std::uintptr_t>(size) == 0;
}

void zero_row(Gradient& g, int r) {
    const auto bytes = static_cast<std::size_t>(g.gx.cols) * sizeof(float);
    std::memset(g.gx.ptr<float>(r), 0, bytes);
    std::memset(g.gy.ptr<float>(r), 0, bytes);
    std::memset(g.magnitude.ptr<float>(r), 0, bytes);
}

}  // namespace

Gradient depth_gradient(const DepthView& depth, bool with_direction) {
    Gradient g;
    depth_gradient(depth, g, with_direction);
    return g;
}

void depth_gradient(const DepthView& depth, Gradient& g, bool with_direction) {
    // create() keeps a plane's buffer when its size and type already match.
    g.gx.create(depth.rows, depth.cols);
    g.gy.create(depth.rows, depth.cols);
    g.magnitude.create(depth.rows, depth.cols);
    if (!depth.empty() && depth.rows >= 3 && depth.cols >= 3 && rows_are_contiguous(depth)) {
        // Every pixel is written below: the planes need no zeroing first.
        zero_row(g, 0);
        zero_row(g, depth.rows - 1);
        for (int r = 1; r + 1 < depth.rows; ++r) {
            g.gx(r, 0) = g.gy(r, 0) = g.magnitude(r, 0) = 0.0f;
            g.gx(r, depth.cols - 1) = g.gy(r, depth.cols - 1) = g.magnitude(r, depth.cols - 1) = 0.0f;
        }
        if (depth.type == DepthType::float32) {
            gradient_contiguous<float>(depth, g);
        } else {
            gradient_contiguous<double>(depth, g);
        }
    } else {
        g.gx.setTo(0.0f);
        g.gy.setTo(0.0f);
        g.magnitude.setTo(0.0f);
        if (depth.type == DepthType::float32) {
            gradient_strided<float>(depth, g);
        } else {
            gradient_strided<double>(depth, g);
        }
    }
    if (!with_direction) {
        g.direction.release();
        return;
    }
    g.direction.create(depth.rows, depth.cols);
    g.direction.setTo(0.0f);
    for (int r = 0; r < depth.rows; ++r) {
        const float* gx = g.gx.ptr<float>(r);
        const float* gy = g.gy.ptr<float>(r);
        const float* mag = g.magnitude.ptr<float>(r);
        float* dir = g.direction.ptr<float>(r);
        for (int c = 0; c < depth.cols; ++c) {
            if (mag[c] > 0.0f) dir[c] = std::atan2(gy[c], gx[c]);
        }
    }
}

}  // namespace graspfind
