#include "normals.hpp"

#include "graspfind/depth.hpp"

#include "cpu.hpp"
#include "kernels/normals_avx2.hpp"

#include <algorithm>
#include <cmath>

namespace graspfind {
namespace {

// Over the 5 x 5 window at (y0, x0): adds to sx and sy, in raster order, the gradients that
// agree with (gx0, gy0) (gx gx0 + gy gy0 > 0). The scalar loop and the four-lane one do the same
// arithmetic in the same order; the lanes add +0.0 for a gradient that does not agree, which
// leaves a sum unchanged (no plane holds -0.0, so no sum is ever -0.0).
void add_agreeing_scalar(const Gradient& g, int y0, int y1, int x0, int x1, double gx0, double gy0, double& sx,
                         double& sy) {
    for (int y = y0; y <= y1; ++y) {
        const float* gx = g.gx.ptr<float>(y);
        const float* gy = g.gy.ptr<float>(y);
        for (int x = x0; x <= x1; ++x) {
            if (gx[x] * gx0 + gy[x] * gy0 > 0.0) {
                sx += gx[x];
                sy += gy[x];
            }
        }
    }
}

//! The window's first value in a gradient plane: its rows follow plane.step[0] bytes apart.
const float* window(const cv::Mat1f& plane, int y0, int x0) {
    return plane.ptr<float>(y0) + x0;
}

// Whether kernels::add_agreeing_5x5_unordered_avx2 may sum a window whose tiles' values span `range`: none
// subnormal, infinite or NaN, and the nonzero ones within 2^24 of each other in exponent.
inline bool sums_in_any_order(const GradientTiles::ExponentRange& range) {
    return !range.unusual && (range.smallest == 0xFFFFFFFFu || range.largest - range.smallest <= (24u << 23));
}

}  // namespace

EdgeNormals::EdgeNormals(const DepthView& depth, GradientTiles& gradient, const std::optional<Camera>& camera,
                         const Config& config)
    : depth_(depth),
      gradient_(gradient),
      camera_(camera),
      rows_(depth.rows),
      cols_(depth.cols),
      antipodal_(config.antipodal_tolerance),
      friction_cone_(std::atan(config.friction_coef)),
      flatness_tolerance_m_(config.flatness_tolerance_m),
      contiguous_float_(depth.type == DepthType::float32 && depth.rows_contiguous()) {}

GradientSum EdgeNormals::agreeing_sum(int r, int c, double gx0, double gy0) const {
    GradientSum s;
    const int y0 = std::max(0, r - 2), y1 = std::min(rows_ - 1, r + 2);
    const int x0 = std::max(0, c - 2), x1 = std::min(cols_ - 1, c + 2);
    gradient_.require(y0, y1, x0, x1);
#ifdef GRASPFIND_AVX2
    if (y1 - y0 == 4 && x1 - x0 == 4 && avx2_enabled()) {
        if (sums_in_any_order(gradient_.exponent_range(y0, y1, x0, x1))) {
            kernels::add_agreeing_5x5_unordered_avx2(
                window(gradient_.planes().gx, y0, x0), window(gradient_.planes().gy, y0, x0),
                static_cast<std::ptrdiff_t>(gradient_.planes().gx.step[0]), gx0, gy0, s.x, s.y);
        } else {
            kernels::add_agreeing_5x5_avx2(window(gradient_.planes().gx, y0, x0), window(gradient_.planes().gy, y0, x0),
                                           static_cast<std::ptrdiff_t>(gradient_.planes().gx.step[0]), gx0, gy0, s.x,
                                           s.y);
        }
        return s;
    }
#endif
    add_agreeing_scalar(gradient_.planes(), y0, y1, x0, x1, gx0, gy0, s.x, s.y);
    return s;
}

std::optional<ImageNormal> EdgeNormals::normal_at(int r, int c, double gx0, double gy0) const {
    const GradientSum s = agreeing_sum(r, c, gx0, gy0);
    const double m = std::hypot(s.x, s.y);
    if (!(m > 0.0)) return std::nullopt;
    return ImageNormal{s.x / m, -s.y / m};
}

// AngleBound::exceeded decides by the dot product wherever it is more than 1e-9 off cos(angle).
// Here the dot product is p / m, p = sx nu - sy nv and m^2 = sx^2 + sy^2, compared with the
// band's ends C through squares (p < C m: p < 0 or p^2 < C^2 m^2, for C >= 0), with no root
// or division. Each side is a few roundings off (sx and sy, sums of floats, neither overflow
// nor underflow when squared), so it decides as the exact p / m does wherever that is more
// than about 1e-15 off C, and p / m is within 1e-14 of normal_at's dot product: outside a band
// 1e-12 wider the cheap test decides the same, and only inside it is the exact one computed.
bool EdgeNormals::agrees_at_step(int r, int c, const ImageNormal& n) const {
    const GradientSum s = agreeing_sum(r, c, n.u, -n.v);
    const double m2 = s.x * s.x + s.y * s.y;
    if (!(m2 > 0.0)) return false;
    const double p = s.x * n.u - s.y * n.v;
    // p < C m, for either sign of C (C < 0 only where the tolerance is near pi/2).
    const double beyond = friction_cone_.clearly_beyond();
    const bool below =
        beyond >= 0.0 ? p < 0.0 || p * p < beyond * beyond * m2 : p < 0.0 && p * p > beyond * beyond * m2;
    if (below) return false;
    const double within = friction_cone_.clearly_within();  // > 0
    if (p > 0.0 && p * p > within * within * m2) return true;
    const double exact = std::hypot(s.x, s.y);
    return !outside_friction_cone(s.x / exact * n.u + -s.y / exact * n.v);
}

// A tilted camera sees no depth step where the top face turns into a side face, and the side
// face's depth gradient is no normal of the crease. But the inverse depth of two planes differs
// by an affine function of the pixel that vanishes on their crease, so its gradient is the
// crease's normal in the image, exactly. Outward: where the surface falls away.
std::optional<ImageNormal> EdgeNormals::crease_normal(const Eigen::Vector3d& top_normal,
                                                      const Eigen::Vector3d& top_point, int r, int c) const {
    const double d = top_normal.dot(top_point);
    const auto excess = [&](int y, int x) -> std::optional<double> {
        const double z = depth_.at(y, x);
        if (!valid_depth(z)) return std::nullopt;
        const Eigen::Vector3d ray((x - camera_->cx) / camera_->fx, (y - camera_->cy) / camera_->fy, 1.0);
        return 1.0 / z - top_normal.dot(ray) / d;
    };
    const auto left = excess(r, c - 1);
    if (!left) return std::nullopt;
    const auto right = excess(r, c + 1);
    if (!right) return std::nullopt;
    const auto up = excess(r - 1, c);
    if (!up) return std::nullopt;
    const auto down = excess(r + 1, c);
    if (!down) return std::nullopt;
    const double eu = (*right - *left) / 2.0, ev = (*down - *up) / 2.0;
    const double m = std::hypot(eu, ev);
    if (!(m > 0.0)) return std::nullopt;
    return ImageNormal{-eu / m, -ev / m};
}

double EdgeNormals::farthest_within_two(int r, int c) const {
#ifdef GRASPFIND_AVX2
    if (r >= 2 && c >= 2 && r + 2 < rows_ && c + 2 < cols_ && contiguous_float_ && avx2_enabled()) {
        return kernels::farthest_5x5_avx2(depth_.row<float>(r - 2) + (c - 2), depth_.row_stride);
    }
#endif
    double farthest = 0.0;
    for (int y = std::max(0, r - 2); y <= std::min(rows_ - 1, r + 2); ++y) {
        for (int x = std::max(0, c - 2); x <= std::min(cols_ - 1, c + 2); ++x) {
            const double z = depth_.at(y, x);
            if (valid_depth(z)) farthest = std::max(farthest, z);
        }
    }
    return farthest;
}

// on_near_side looks no further than two pixels out (rounded, along each axis), so where no
// depth there is farther than z1 by the tolerance, it must fail, and a far-side edge pixel is
// dropped before its normal is computed. fl(z - z1) grows with z, so the farthest depth decides for all.
bool EdgeNormals::may_be_near_side(int r, int c, double z1) const {
    const double farthest = farthest_within_two(r, c);
    return farthest > 0.0 && farthest - z1 > flatness_tolerance_m_;
}

// Two pixels: a pixel step along a slanted normal can land on the band's other near-side pixel.
bool EdgeNormals::on_near_side(int r, int c, const ImageNormal& n, double z1) const {
    const double dom = std::max(std::abs(n.u), std::abs(n.v));
    // (k n.u) / dom for k = 1, 2: doubling is exact, so (2 n.u) / dom = 2 (n.u / dom).
    return falls_away_within_two(depth_, r, c, n.u / dom, n.v / dom, z1, flatness_tolerance_m_);
}

}  // namespace graspfind
