// The supporting plane (the table) under the objects, fitted to the depth image by RANSAC.
#pragma once

#include "graspfind/types.hpp"

namespace graspfind {

// The supporting plane (the table) as inverse depth affine in the pixel: 1/z = a u + b v + c.
// A plane in 3-D has exactly this form for any pinhole camera, so no intrinsics are needed.
struct SupportPlane {
    double a = 0.0, b = 0.0, c = 0.0;
    bool found = false;
    double depth_at(double u, double v) const { return 1.0 / (a * u + b * v + c); }
};

// RANSAC (adaptive stopping, at most 200 draws) over a grid of ~1500 valid pixels with a fixed seed (the same frame
// always gives the same plane), inliers within `tolerance_m` of depth, then least squares on them. found = false when
// fewer than 3 valid pixels or no plane explains a quarter of the sample.
SupportPlane fit_support_plane(const DepthView& depth, double tolerance_m);

}  // namespace graspfind
