#include "graspfind/gradient.hpp"

#include "graspfind/depth.hpp"

#include "cpu.hpp"
#include "walk.hpp"
#include "kernels/gradient_avx2.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <iterator>
#include <limits>

namespace graspfind {
namespace {

// The reference arithmetic, one pixel: the stencil in double, hypot in double, each result
// rounded once to float. Every path below gives exactly these floats.
// `mag` may be null: planes without a magnitude (GradientTiles) skip the hypot.
//! Whether the five depths a pixel's stencil reads are all valid (NaN fails every comparison,
//! so valid_depth rejects it with 0, inf and negatives).
inline bool stencil_valid(double left, double right, double up, double down, double centre) {
    return valid_depth(left) && valid_depth(right) && valid_depth(up) && valid_depth(down) && valid_depth(centre);
}

inline void reference_pixel(double left, double right, double up, double down, double centre, float& gx, float& gy,
                            float* mag) {
    if (!stencil_valid(left, right, up, down, centre)) {
        gx = gy = 0.0f;
        if (mag) *mag = 0.0f;
        return;
    }
    const double dx = (right - left) / 2.0;
    const double dy = (up - down) / 2.0;
    gx = static_cast<float>(dx);
    gy = static_cast<float>(dy);
    if (mag) *mag = static_cast<float>(std::hypot(dx, dy));
}

//! Row r of the magnitude plane, or null where the planes have none.
float* magnitude_row(Gradient& g, int r) {
    return g.magnitude.empty() ? nullptr : g.magnitude.ptr<float>(r);
}

// Any byte strides: the reference, pixel by pixel, on the interior rows [r0, r1) and columns
// [c0, c1).
template <typename T>
void gradient_strided(const DepthView& depth, Gradient& g, int r0, int r1, int c0, int c1) {
    const auto* base = static_cast<const unsigned char*>(depth.data);
    auto at = [&](int r, int c) -> double {
        T v;
        std::memcpy(&v, base + r * depth.row_stride + c * depth.col_stride, sizeof(T));
        return static_cast<double>(v);
    };
    for (int r = r0; r < r1; ++r) {
        float* gx = g.gx.ptr<float>(r);
        float* gy = g.gy.ptr<float>(r);
        float* mag = magnitude_row(g, r);
        for (int c = c0; c < c1; ++c) {
            reference_pixel(at(r, c - 1), at(r, c + 1), at(r - 1, c), at(r + 1, c), at(r, c), gx[c], gy[c],
                            mag ? mag + c : nullptr);
        }
    }
}

// The reference at column c of a view whose rows are contiguous arrays of T.
template <typename T>
void reference_at(const T* above, const T* row, const T* below, int c, float& gx, float& gy, float* mag) {
    reference_pixel(static_cast<double>(row[c - 1]), static_cast<double>(row[c + 1]), static_cast<double>(above[c]),
                    static_cast<double>(below[c]), static_cast<double>(row[c]), gx, gy, mag);
}

// One row of such a view, pixel by pixel.
template <typename T>
void gradient_row_scalar(const T* above, const T* row, const T* below, int begin, int end, float* gx, float* gy,
                         float* mag) {
    for (int c = begin; c < end; ++c) reference_at(above, row, below, c, gx[c], gy[c], mag ? mag + c : nullptr);
}

// Row by row: the AVX2 kernel where it runs, then the reference on the columns it left.
template <typename T>
void gradient_contiguous(const DepthView& depth, Gradient& g, int r0, int r1, int c0, int c1) {
    for (int r = r0; r < r1; ++r) {
        const T *above = depth.row<T>(r - 1), *row = depth.row<T>(r), *below = depth.row<T>(r + 1);
        float *gx = g.gx.ptr<float>(r), *gy = g.gy.ptr<float>(r), *mag = magnitude_row(g, r);
        int c = c0;
#ifdef GRASPFIND_AVX2
        if (avx2_enabled()) c = kernels::gradient_row_avx2(above, row, below, c0, c1, gx, gy, mag);
#endif
        gradient_row_scalar(above, row, below, c, c1, gx, gy, mag);
    }
}

void zero(Gradient& g, int r, int c0, int c1) {
    const auto bytes = static_cast<std::size_t>(c1 - c0) * sizeof(float);
    std::memset(g.gx.ptr<float>(r) + c0, 0, bytes);
    std::memset(g.gy.ptr<float>(r) + c0, 0, bytes);
    if (float* mag = magnitude_row(g, r)) std::memset(mag + c0, 0, bytes);
}

// depth_gradient's gx, gy and magnitude (where the planes have one) on the window [r0, r1) x [c0, c1) of planes already
// sized to the depth: the image border zero, the interior computed. Every pixel of the window
// is written, and each pixel's values depend on nothing but its stencil, so any tiling of the
// image gives the same planes.
void gradient_window(const DepthView& depth, Gradient& g, int r0, int r1, int c0, int c1) {
    for (int r = r0; r < r1; ++r) {
        if (r == 0 || r == depth.rows - 1) {
            zero(g, r, c0, c1);
            continue;
        }
        if (c0 == 0) zero(g, r, 0, 1);
        if (c1 == depth.cols && depth.cols > 1) zero(g, r, depth.cols - 1, depth.cols);
    }
    const int ra = std::max(r0, 1), rb = std::min(r1, depth.rows - 1);
    const int ca = std::max(c0, 1), cb = std::min(c1, depth.cols - 1);
    if (ra >= rb || ca >= cb) return;
    const bool f32 = depth.type == DepthType::float32;
    if (depth.rows_contiguous()) {
        f32 ? gradient_contiguous<float>(depth, g, ra, rb, ca, cb)
            : gradient_contiguous<double>(depth, g, ra, rb, ca, cb);
    } else {
        f32 ? gradient_strided<float>(depth, g, ra, rb, ca, cb) : gradient_strided<double>(depth, g, ra, rb, ca, cb);
    }
}

void create_planes(const DepthView& depth, Gradient& g, bool with_magnitude) {
    // create() keeps a plane's buffer when its size and type already match.
    g.gx.create(depth.rows, depth.cols);
    g.gy.create(depth.rows, depth.cols);
    if (with_magnitude) {
        g.magnitude.create(depth.rows, depth.cols);
    } else {
        g.magnitude.release();
    }
}

// ---------------------------------------------------------------- edges

// The exact test on one interior pixel of a contiguous view.
template <typename T>
bool is_edge(const T* above, const T* row, const T* below, int c, float threshold) {
    float gx, gy, mag;
    reference_at(above, row, below, c, gx, gy, &mag);
    return mag >= threshold;
}

// A lower bound on q = (right - left)^2 + (up - down)^2, computed in T, at every edge:
// magnitude >= threshold means hypot >= threshold (1 - 2^-24) before the rounding to float, so
// (R - L)^2 + (U - D)^2 >= 4 threshold^2 (1 - 2^-23), and computing q in T loses at most a
// few units of 2^-24 more; the bound leaves 1e-4. Below 1e-30 squares may be subnormal, whose
// error is no longer relative: then no bound (0), and every pixel gets the exact test.
template <typename T>
T edge_bound(float threshold) {
    const double bound = 4.0 * static_cast<double>(threshold) * threshold * (1.0 - 1e-4);
    if (!(bound >= 1e-30) || !(bound < 1e30)) return T(0);
    return std::nextafter(static_cast<T>(bound), T(0));
}

// Bounds of q that decide without hypot: below `maybe`, no edge (edge_bound); at or above
// `certain`, with the five depths of the stencil valid, an edge. The upper bound's proof runs as
// the lower one's: q in T is within (1 + 2^-24)^4 of the exact sum of squares, so q >= 4 t^2 (1 +
// 2e-4) puts the exact hypot above t (1 + 9e-5), glibc's hypot (within an ulp) above t, and its
// rounding to float at or above the float t. Overflow to inf needs depths far apart, whose hypot
// is then far above t too (at most 1.5e30: no float overflows). Where t^2 is tiny or huge, no
// certain bound (inf): every pixel gets the exact test.
template <typename T>
struct EdgeBounds {
    T maybe, certain;
};
template <typename T>
EdgeBounds<T> edge_bounds(float threshold) {
    const double certain = 4.0 * static_cast<double>(threshold) * threshold * (1.0 + 2e-4);
    const bool usable = certain >= 1e-30 && certain < 1e30;
    return {edge_bound<T>(threshold), usable
                                          ? std::nextafter(static_cast<T>(certain), std::numeric_limits<T>::infinity())
                                          : std::numeric_limits<T>::infinity()};
}

// Pixels [c0, c1) of one row, one at a time: the same bound, then the exact test.
template <typename T>
void edges_in_row_scalar(const T* above, const T* row, const T* below, int c0, int c1, EdgeBounds<T> bounds,
                         float threshold, int index0, std::vector<int>& out) {
    for (int c = c0; c < c1; ++c) {
        const T a = row[c + 1] - row[c - 1], b = above[c] - below[c];
        const T q = a * a + b * b;
        if (q < bounds.maybe) continue;  // NaN compares false: exact test
        const bool certain = q >= bounds.certain && stencil_valid(row[c - 1], row[c + 1], above[c], below[c], row[c]);
        if (certain || is_edge(above, row, below, c, threshold)) out.push_back(index0 + c);
    }
}

#ifdef GRASPFIND_AVX2
// The AVX2 kernel's bounds, then the exact test on the columns it could not decide alone.
// Returns the first column not done.
template <typename T>
int edges_in_row_avx2(const T* above, const T* row, const T* below, int c0, int c1, EdgeBounds<T> bounds,
                      float threshold, int index0, std::vector<kernels::EdgeCandidate>& candidates,
                      std::vector<int>& out) {
    const kernels::EdgeCandidates found =
        kernels::edge_candidates_avx2(above, row, below, c0, c1, bounds.maybe, bounds.certain, candidates.data());
    for (int i = 0; i < found.count; ++i) {
        const kernels::EdgeCandidate& e = candidates[static_cast<std::size_t>(i)];
        if (e.sure || is_edge(above, row, below, e.column, threshold)) out.push_back(index0 + e.column);
    }
    return found.next_column;
}
#endif

template <typename T>
void edges_contiguous(const DepthView& depth, float threshold, std::vector<int>& out) {
    const EdgeBounds<T> bounds = edge_bounds<T>(threshold);
#ifdef GRASPFIND_AVX2
    const bool avx2 = avx2_enabled();
    std::vector<kernels::EdgeCandidate> candidates(avx2 ? static_cast<std::size_t>(depth.cols) : 0);
#endif
    for (int r = 1; r + 1 < depth.rows; ++r) {
        const T *above = depth.row<T>(r - 1), *row = depth.row<T>(r), *below = depth.row<T>(r + 1);
        const int index0 = r * depth.cols;
        int c = 1;
#ifdef GRASPFIND_AVX2
        if (avx2)
            c = edges_in_row_avx2(above, row, below, 1, depth.cols - 1, bounds, threshold, index0, candidates, out);
#endif
        edges_in_row_scalar(above, row, below, c, depth.cols - 1, bounds, threshold, index0, out);
    }
}

// GradientTiles::ExponentRange of gx and gy over rows [r0, r1) x columns [c0, c1).
GradientTiles::ExponentRange exponent_range_scalar(const Gradient& g, int r0, int r1, int c0, int c1) {
    GradientTiles::ExponentRange range;
    for (int r = r0; r < r1; ++r) {
        for (const float* row : {g.gx.ptr<float>(r), g.gy.ptr<float>(r)}) {
            for (int c = c0; c < c1; ++c) {
                std::uint32_t bits;
                std::memcpy(&bits, row + c, sizeof bits);
                const std::uint32_t e = bits & 0x7F800000u;
                if ((bits & 0x7FFFFFFFu) == 0) continue;  // +-0
                if (e == 0 || e == 0x7F800000u) range.unusual = true;
                if (e == 0) continue;
                range.largest = std::max(range.largest, e);
                range.smallest = std::min(range.smallest, e);
            }
        }
    }
    return range;
}

GradientTiles::ExponentRange exponent_range_of(const Gradient& g, int r0, int r1, int c0, int c1) {
#ifdef GRASPFIND_AVX2
    if (c1 - c0 == GradientTiles::kTileCols && avx2_enabled()) {
        // The planes have one size, so one row step.
        const kernels::ExponentBits e = kernels::exponent_range_16_avx2(
            g.gx.ptr<float>(r0) + c0, g.gy.ptr<float>(r0) + c0, static_cast<std::ptrdiff_t>(g.gx.step[0]), r1 - r0);
        return {e.largest, e.smallest, e.unusual};
    }
#endif
    return exponent_range_scalar(g, r0, r1, c0, c1);
}

}  // namespace

void find_edges(const DepthView& depth, float threshold, std::vector<int>& out) {
    out.clear();
    if (depth.rows < 3 || depth.cols < 3) return;  // no interior
    if (!(threshold > 0.0f) || !depth.rows_contiguous()) {
        // Every pixel an edge (a threshold that rounds to 0), or strides the reference must read.
        Gradient g;
        depth_gradient(depth, g, false);
        for (int r = 1; r + 1 < depth.rows; ++r) {
            const float* mag = g.magnitude.ptr<float>(r);
            for (int c = 1; c + 1 < depth.cols; ++c) {
                if (mag[c] >= threshold) out.push_back(r * depth.cols + c);
            }
        }
        return;
    }
    depth.type == DepthType::float32 ? edges_contiguous<float>(depth, threshold, out)
                                     : edges_contiguous<double>(depth, threshold, out);
}

namespace {

// Half the depth's rise from half_span pixels before (r, c) to half_span after, along one axis
// (right or down positive): the central difference at half_span 1. NaN where its stencil leaves
// the image or touches a missing reading.
inline double span_difference(const DepthView& depth, int r, int c, int dr, int dc, int half_span = 1) {
    constexpr double kNone = std::numeric_limits<double>::quiet_NaN();
    const int r0 = r - dr * half_span, c0 = c - dc * half_span, r1 = r + dr * half_span, c1 = c + dc * half_span;
    if (r0 < 0 || c0 < 0 || r1 >= depth.rows || c1 >= depth.cols) return kNone;
    const double before = depth.at(r0, c0), after = depth.at(r1, c1);
    if (!valid_depth(before) || !valid_depth(after)) return kNone;
    return (after - before) / 2.0;
}

//! A pixel step (su, sv) along (dx, dy), to the nearest of the eight directions (tan 22.5
//! degrees splits them).
struct NeighbourStep {
    int su, sv;
};
inline NeighbourStep step_along(double dx, double dy) {
    constexpr double kTan22_5 = 0.41421356237309503;
    return {std::abs(dx) > kTan22_5 * std::abs(dy) ? (dx > 0.0 ? 1 : -1) : 0,
            std::abs(dy) > kTan22_5 * std::abs(dx) ? (dy > 0.0 ? 1 : -1) : 0};
}

double central_difference(const DepthView& depth, int r, int c, int dr, int dc) {
    return span_difference(depth, r, c, dr, dc);
}

// The part of the difference d at a pixel that the surface's slope beside it (the differences
// kSlopeOffsetPx before and after, along the same axis) does not explain. The slope is the smaller
// of the two where both can be read, the one where only one can (a step beside a hole or near the
// border keeps its other side's slope), 0 where neither can; a difference pointing the other way
// (a ridge or a trough, not a slope) counts 0.
double step_part(const DepthView& depth, int r, int c, int dr, int dc, double d) {
    double slope = std::numeric_limits<double>::infinity();
    for (const int side : {-kSlopeOffsetPx, kSlopeOffsetPx}) {
        const double beside = central_difference(depth, r + side * dr, c + side * dc, dr, dc);
        if (std::isnan(beside)) continue;
        slope = std::min(slope, beside * d > 0.0 ? std::abs(beside) : 0.0);
    }
    return std::isinf(slope) ? std::abs(d) : std::max(0.0, std::abs(d) - slope);
}

}  // namespace

void keep_steps(const DepthView& depth, float threshold, std::vector<int>& edges, double noise_sigma_1m) {
    const double t = threshold;
    const double sigmas = kEdgeNoiseSigmas * noise_sigma_1m;
    edges.erase(std::remove_if(edges.begin(), edges.end(),
                               [&](int e) {
                                   const int r = e / depth.cols, c = e % depth.cols;
                                   const double dx = central_difference(depth, r, c, 0, 1);
                                   const double dy = central_difference(depth, r, c, 1, 0);
                                   if (std::isnan(dx) || std::isnan(dy)) return false;  // not find_edges'
                                   const double z = depth.at(r, c);
                                   const double floor = std::max(t, sigmas * z * z);
                                   // A step part is at most its difference: where the difference
                                   // is under the noise's floor, so is the step, and its slopes
                                   // need not be read (most of a noisy frame's far edges).
                                   if (dx * dx + dy * dy < floor * floor) return true;
                                   const double x = step_part(depth, r, c, 0, 1, dx);
                                   const double y = step_part(depth, r, c, 1, 0, dy);
                                   return x * x + y * y < floor * floor;
                               }),
                edges.end());
}

namespace {

// The part of the rise d (span_difference at kBlendedStepHalfSpanPx) at a pixel that the steeper
// of the surfaces beside it, read 2 kBlendedStepHalfSpanPx before and after at the same span, does
// not explain, whichever way that one slopes (one side where only one can be read, the whole rise
// where neither can). A filter's ramp lies between two faces each flat beside it; a curved
// wall's fall (a bowl's, a cylinder's) has the rim or the body sloping on one side.
double rise_between_flat_sides(const DepthView& depth, int r, int c, int dr, int dc, double d) {
    constexpr int h = kBlendedStepHalfSpanPx;
    double slope = 0.0;
    for (const int side : {-2 * h, 2 * h}) {
        const double beside = span_difference(depth, r + side * dr, c + side * dc, dr, dc, h);
        if (!std::isnan(beside)) slope = std::max(slope, std::abs(beside));
    }
    return std::max(0.0, std::abs(d) - slope);
}

// The rise from `before` to `after` where both are valid depths, 0 where not.
inline float readable_rise(float before, float after) {
    return valid_depth(before) && valid_depth(after) ? after - before : 0.0f;
}

// rise_between_flat_sides in float, for full rises (twice the half ones), with room for float's
// rounding: the rise past the steeper side, plus 1e-5 of both (each of the three differences is
// within 2^-24 of itself).
inline float rise_past_sides(float rise, float side_before, float side_after) {
    const float magnitude = std::abs(rise), slope = std::max(std::abs(side_before), std::abs(side_after));
    return std::max(magnitude - slope, 0.0f) + 1e-5f * (magnitude + slope);
}

// add_blended_steps' scan of float rows, a pixel at a time (kernels::blended_candidates_avx2's
// reference, and the columns it leaves): the columns of
// [c0, c1) whose stencil is valid and whose q = (2 x half the rise)^2, before and after the
// sides are taken off, is no less than `least` nor than 0.99 (noise_scale z^2)^2, into `out`;
// returns how many. A side off the image or on a missing depth is no slope, as in
// rise_between_flat_sides (off the top or the bottom, the caller passes the near row as the far
// one: a rise from a depth to itself is 0).
int blended_candidates_scalar(const kernels::BlendedRows& rows, int half_span, int c0, int c1, int cols, float least,
                              float noise_scale, int* out) {
    const int h = half_span;
    int count = 0;
    for (int c = c0; c < c1; ++c) {
        const float left = rows.row[c - h], right = rows.row[c + h], up = rows.above[c], down = rows.below[c];
        const float z = rows.row[c];
        const float a = right - left, b = down - up, q = a * a + b * b;
        if (!(q >= least)) continue;
        const float noise = noise_scale * z * z, floor = std::max(least, 0.99f * noise * noise);
        const float x = rise_past_sides(a, c >= 3 * h ? readable_rise(rows.row[c - 3 * h], left) : 0.0f,
                                        c + 3 * h < cols ? readable_rise(right, rows.row[c + 3 * h]) : 0.0f);
        const float y =
            rise_past_sides(b, readable_rise(rows.far_above[c], up), readable_rise(down, rows.far_below[c]));
        if (q >= floor && x * x + y * y >= floor && stencil_valid(left, right, up, down, z)) out[count++] = c;
    }
    return count;
}

}  // namespace

void add_blended_steps(const DepthView& depth, float threshold, double noise_sigma_1m, std::vector<int>& edges) {
    constexpr int h = kBlendedStepHalfSpanPx;
    if (depth.rows <= 2 * h || depth.cols <= 2 * h) return;
    const double t = threshold;
    const double sigmas = kEdgeNoiseSigmas * noise_sigma_1m;
    const auto span_squared = [&](int r, int c) {
        const double x = span_difference(depth, r, c, 0, 1, h), y = span_difference(depth, r, c, 1, 0, h);
        return std::isnan(x) || std::isnan(y) ? -1.0 : x * x + y * y;
    };
    if (!std::is_sorted(edges.begin(), edges.end())) std::sort(edges.begin(), edges.end());
    std::vector<std::uint8_t> is_edge(static_cast<std::size_t>(depth.rows) * static_cast<std::size_t>(depth.cols), 0);
    for (const int e : edges) is_edge[static_cast<std::size_t>(e)] = 1;
    std::vector<int> added;
    // Most pixels' rise is far under the floor, or is a receding surface's, explained by its
    // sides: float rows are first scanned in float, with room for its rounding
    // (blended_candidates_scalar, a register at a time where the machine has AVX2), and only the
    // columns that may pass both get the exact arithmetic.
    const bool float_rows = depth.type == DepthType::float32 && depth.rows_contiguous();
    const auto least = static_cast<float>(4.0 * t * t * 0.99);  // (2 x half the rise)^2
    const auto noise_scale = static_cast<float>(2.0 * sigmas);
#ifdef GRASPFIND_AVX2
    const bool avx2 = avx2_enabled();
#endif
    std::vector<int> columns(static_cast<std::size_t>(depth.cols));
    for (int r = h; r + h < depth.rows; ++r) {
        int count = 0;
        if (float_rows) {
            // A far row off the image is the near row, so that its side is no slope and the
            // kernel reads every row (the scalar scan of the 24 rows near the top and the bottom
            // took 18.6 M of 176 M instructions on two qtilt30 frames, the kernel 72 M).
            const float* above = depth.row<float>(r - h);
            const float* below = depth.row<float>(r + h);
            const kernels::BlendedRows rows{r >= 3 * h ? depth.row<float>(r - 3 * h) : above, above,
                                            depth.row<float>(r), below,
                                            r + 3 * h < depth.rows ? depth.row<float>(r + 3 * h) : below};
            const auto scalar = [&](int c0, int c1) {
                count +=
                    blended_candidates_scalar(rows, h, c0, c1, depth.cols, least, noise_scale, columns.data() + count);
            };
            // The kernel reads the sides: its columns and rows keep them on the image.
            int c = h;
#ifdef GRASPFIND_AVX2
            if (avx2 && depth.cols > 6 * h) {
                scalar(h, 3 * h);
                const kernels::EdgeCandidates found = kernels::blended_candidates_avx2(
                    rows, h, 3 * h, depth.cols - 3 * h, least, noise_scale, columns.data() + count);
                c = found.next_column;
                count += found.count;
            }
#endif
            scalar(c, depth.cols - h);
        } else {
            for (int c = h; c + h < depth.cols; ++c) columns[static_cast<std::size_t>(count++)] = c;
        }
        for (int i = 0; i < count; ++i) {
            const int c = columns[static_cast<std::size_t>(i)];
            const double z = depth.at(r, c);
            if (!valid_depth(z)) continue;
            const double dx = span_difference(depth, r, c, 0, 1, h), dy = span_difference(depth, r, c, 1, 0, h);
            if (std::isnan(dx) || std::isnan(dy)) continue;
            const double floor = std::max(t, sigmas * z * z);
            const double squared = dx * dx + dy * dy;
            if (squared < floor * floor) continue;
            // The ridge of the rise across the blend, along it (to the nearest of the eight
            // directions, depth growing along (su, sv)): larger than the neighbour on the near
            // side, no smaller than the one on the far side. A plateau, the rise of a step blended
            // over fewer than 2h - 1 pixels, keeps its nearest pixel: the object's side. (Asked
            // first: of the pixels whose rise passes, about one in four is a ridge.)
            const NeighbourStep along = step_along(dx, dy);
            const int su = along.su, sv = along.sv;
            if (span_squared(r - sv, c - su) >= squared || span_squared(r + sv, c + su) > squared) continue;
            const double x = rise_between_flat_sides(depth, r, c, 0, 1, dx);
            const double y = rise_between_flat_sides(depth, r, c, 1, 0, dy);
            if (x * x + y * y < floor * floor) continue;
            // A step the central differences saw already, within the span, is not seen twice.
            bool seen = false;
            for (int k = -h; k <= h && !seen; ++k) {
                seen = is_edge[static_cast<std::size_t>((r + k * sv) * depth.cols + c + k * su)] != 0;
            }
            if (!seen) added.push_back(r * depth.cols + c);
        }
    }
    if (added.empty()) return;
    std::vector<int> merged;
    merged.reserve(edges.size() + added.size());
    std::set_union(edges.begin(), edges.end(), added.begin(), added.end(), std::back_inserter(merged));
    edges.swap(merged);
}

void keep_ridges(const DepthView& depth, std::vector<int>& edges, double flatness_tolerance_m) {
    // The central differences at (r, c), NaN where they cannot be read.
    struct Differences {
        double x, y;
        bool unreadable() const { return std::isnan(x) || std::isnan(y); }
        double squared() const { return x * x + y * y; }
    };
    const auto gradient_at = [&](int r, int c) {
        return Differences{central_difference(depth, r, c, 0, 1), central_difference(depth, r, c, 1, 0)};
    };
    const auto inside = [&](int y, int x) { return y >= 0 && x >= 0 && y < depth.rows && x < depth.cols; };
    std::vector<int> kept;
    kept.reserve(edges.size());
    for (const int e : edges) {
        const int r = e / depth.cols, c = e % depth.cols;
        const Differences g = gradient_at(r, c);
        if (g.unreadable()) {
            kept.push_back(e);  // not find_edges': left as it is
            continue;
        }
        // The neighbour across the edge, along the gradient (k > 0), where the depth grows:
        // outward, towards the step's far side.
        const NeighbourStep along = step_along(g.x, g.y);
        const int su = along.su, sv = along.sv;
        // Whether the outward neighbour (k = 1) is no far side, so that it could start the pair
        // itself: the search's near-side rule at it.
        const auto outward_starts_the_pair = [&]() {
            const double z = depth.at(r + sv, c + su);
            return valid_depth(z) && falls_away_within_two(depth, r + sv, c + su, su, sv, z, flatness_tolerance_m);
        };
        const auto gives_way_to = [&](int k) {  // a neighbour off the image or unreadable: no
            const int y = r + k * sv, x = c + k * su;
            if (!inside(y, x)) return false;
            const Differences there = gradient_at(y, x);
            if (there.unreadable() || there.squared() <= g.squared()) return false;
            return k < 0 || outward_starts_the_pair();
        };
        if (!gives_way_to(-1) && !gives_way_to(1)) kept.push_back(e);
    }
    edges.swap(kept);
}

void find_steps(const DepthView& depth, float threshold, double noise_sigma_1m, std::vector<int>& out) {
    find_edges(depth, threshold, out);
    keep_steps(depth, threshold, out, noise_sigma_1m);
}

void GradientTiles::reset(const DepthView& depth) {
    depth_ = depth;
    create_planes(depth, planes_, false);
    const int tile_rows = (depth.rows + kTileRows - 1) / kTileRows;
    tile_cols_ = (depth.cols + kTileCols - 1) / kTileCols;
    done_.assign(static_cast<std::size_t>(tile_rows) * static_cast<std::size_t>(tile_cols_), 0);
    exponents_.resize(done_.size());
}

void GradientTiles::compute_tile(int tile_row, int tile_col) {
    const int r0 = tile_row * kTileRows, r1 = std::min(r0 + kTileRows, depth_.rows);
    const int c0 = tile_col * kTileCols, c1 = std::min(c0 + kTileCols, depth_.cols);
    gradient_window(depth_, planes_, r0, r1, c0, c1);
    exponents_[tile(tile_row, tile_col)] = exponent_range_of(planes_, r0, r1, c0, c1);
    done_[tile(tile_row, tile_col)] = 1;
}

Gradient depth_gradient(const DepthView& depth, bool with_direction) {
    Gradient g;
    depth_gradient(depth, g, with_direction);
    return g;
}

void depth_gradient(const DepthView& depth, Gradient& g, bool with_direction) {
    create_planes(depth, g, true);
    gradient_window(depth, g, 0, depth.rows, 0, depth.cols);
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
