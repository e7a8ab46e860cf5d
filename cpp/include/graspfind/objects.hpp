// Which pixels belong to objects, and which object: the report's colour test (an orange, red
// or yellow midpoint) and, for objects of any colour, a test against the supporting plane.
#pragma once

#include "graspfind/types.hpp"

#include <opencv2/core.hpp>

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

// The report's colour test on one pixel: HSV hue in one of `config.object_hues`, saturation at
// least min_saturation and value at least min_value (HSV as in OpenCV, hue in degrees).
bool is_object_color(std::uint8_t r, std::uint8_t g, std::uint8_t b, const Config& config);

// Object regions: 8-connected components of the object mask (colour or foreground, as
// `config.object_test` and the presence of `rgb` decide), components smaller than
// min_object_area_px dropped. Label 0 is "no object", objects are 1..count.
struct ObjectLabels {
    cv::Mat1i labels;
    int count = 0;
};
ObjectLabels label_objects(const DepthView& depth, const RgbView& rgb, const Config& config);

// The same into `out`, with `mask` (the 0/1 object mask) as scratch: both keep their buffers
// when their size already matches, so a caller that keeps them across frames allocates nothing.
void label_objects(const DepthView& depth, const RgbView& rgb, const Config& config, ObjectLabels& out,
                   cv::Mat1b& mask);

//! The object test actually used: `automatic` resolved by whether an RGB image is given.
ObjectTest resolved_object_test(const Config& config, const RgbView& rgb);

}  // namespace graspfind
