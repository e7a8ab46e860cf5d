// Stage 1: the depth image's gradient, as in the report.
#pragma once

#include "graspfind/types.hpp"

#include <opencv2/core.hpp>

namespace graspfind {

struct Gradient {
    cv::Mat1f gx;         //!< d depth / d x, metres per pixel, right positive
    cv::Mat1f gy;         //!< d depth / d y, metres per pixel, up positive
    cv::Mat1f magnitude;  //!< hypot(gx, gy); 0 where no gradient is defined
    cv::Mat1f direction;  //!< atan2(gy, gx) in (-pi, pi]; empty unless asked for
};

// Central differences with the report's signs (right and up positive):
//   gx = (d[y][x+1] - d[y][x-1]) / 2,   gy = (d[y-1][x] - d[y+1][x]) / 2
// magnitude = hypot(gx, gy), direction = atan2(gy, gx).
// A pixel whose stencil touches an invalid depth (0, NaN, inf, < 0) or the image border gets
// gx = gy = magnitude = direction = 0, so it can never become an edge.
// The search needs the direction only at edge pixels, so `with_direction = false` skips the
// per-pixel atan2 and leaves `direction` empty.
Gradient depth_gradient(const DepthView& depth, bool with_direction = true);

// The same into `out`, reusing its planes' buffers when their size already matches (a caller
// that keeps one Gradient across frames of one size allocates nothing after the first).
// The planes are overwritten in place, so `out` must not share them with anything still read.
void depth_gradient(const DepthView& depth, Gradient& out, bool with_direction = true);

//! Whether a depth reading is usable: finite and positive.
inline bool valid_depth(double z) {
    return z > 0.0 && z < 1e30;
}

}  // namespace graspfind
