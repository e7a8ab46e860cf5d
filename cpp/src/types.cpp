#include "graspfind/types.hpp"

#include <cmath>
#include <stdexcept>

namespace graspfind {
namespace {

std::string number(double x) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", x);
    return buf;
}

template <typename T>
DepthView contiguous_view(const std::vector<T>& depth, int rows, int cols, DepthType type) {
    if (rows < 0 || cols < 0 || depth.size() != static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols)) {
        throw std::invalid_argument("depth: " + std::to_string(depth.size()) + " values do not fill " +
                                    std::to_string(rows) + " x " + std::to_string(cols));
    }
    return DepthView{
        depth.data(), rows, cols, static_cast<std::ptrdiff_t>(sizeof(T)) * cols, static_cast<std::ptrdiff_t>(sizeof(T)),
        type};
}

// Each check names the field as the user spells it: "config.edge_threshold".
void require(bool ok, const char* field, const char* what, double got) {
    if (!ok) {
        throw std::invalid_argument(std::string("config: ") + field + " must be " + what + ", got " + number(got));
    }
}

bool positive(double x) {
    return std::isfinite(x) && x > 0.0;
}
bool non_negative(double x) {
    return std::isfinite(x) && x >= 0.0;
}
bool unit(double x) {
    return std::isfinite(x) && x >= 0.0 && x <= 1.0;
}

}  // namespace

DepthView view_of(const std::vector<float>& depth, int rows, int cols) {
    return contiguous_view(depth, rows, cols, DepthType::float32);
}

DepthView view_of(const std::vector<double>& depth, int rows, int cols) {
    return contiguous_view(depth, rows, cols, DepthType::float64);
}

RgbView view_of(const std::vector<std::uint8_t>& rgb, int rows, int cols) {
    if (rows < 0 || cols < 0 || rgb.size() != static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols) * 3) {
        throw std::invalid_argument("rgb: " + std::to_string(rgb.size()) + " bytes do not fill " +
                                    std::to_string(rows) + " x " + std::to_string(cols) + " x 3");
    }
    return RgbView{rgb.data(), rows, cols, static_cast<std::ptrdiff_t>(3) * cols, 3, 1};
}

void validate(const Camera& camera) {
    const std::pair<const char*, double> focal[] = {{"fx", camera.fx}, {"fy", camera.fy}};
    for (const auto& [name, value] : focal) {
        if (!positive(value)) {
            throw std::invalid_argument(std::string("camera: ") + name + " must be positive and finite, got " +
                                        number(value));
        }
    }
    const std::pair<const char*, double> centre[] = {{"cx", camera.cx}, {"cy", camera.cy}};
    for (const auto& [name, value] : centre) {
        if (!std::isfinite(value)) {
            throw std::invalid_argument(std::string("camera: ") + name + " must be finite, got " + number(value));
        }
    }
    if (camera.width < 0 || camera.height < 0 || (camera.width == 0) != (camera.height == 0)) {
        throw std::invalid_argument("camera: width and height must both be positive, or both 0 (not known), got " +
                                    std::to_string(camera.width) + " x " + std::to_string(camera.height));
    }
}

Camera resized(const Camera& camera, int width, int height) {
    validate(camera);
    if (camera.width == 0) {
        throw std::invalid_argument(
            "camera: resized needs the image size its intrinsics belong to; give the camera width and height");
    }
    if (width <= 0 || height <= 0) {
        throw std::invalid_argument("resized: width and height must be positive, got " + std::to_string(width) + " x " +
                                    std::to_string(height));
    }
    const double sx = static_cast<double>(width) / camera.width, sy = static_cast<double>(height) / camera.height;
    return Camera{camera.fx * sx, camera.fy * sy, (camera.cx + 0.5) * sx - 0.5, (camera.cy + 0.5) * sy - 0.5,
                  width,          height};
}

void validate(const Config& c) {
    require(positive(c.edge_threshold), "edge_threshold", "positive and finite (metres per pixel)", c.edge_threshold);
    require(positive(c.antipodal_tolerance) && c.antipodal_tolerance <= M_PI / 2, "antipodal_tolerance",
            "in (0, pi/2] radians", c.antipodal_tolerance);
    require(positive(c.friction_coef), "friction_coef", "positive and finite", c.friction_coef);
    require(positive(c.max_opening_m), "max_opening_m", "positive and finite", c.max_opening_m);
    require(non_negative(c.min_width_m) && c.min_width_m < c.max_opening_m, "min_width_m",
            "non-negative and below max_opening_m", c.min_width_m);
    require(positive(c.max_opening_px) && c.max_opening_px <= 1e5, "max_opening_px", "in (0, 1e5]", c.max_opening_px);
    require(non_negative(c.min_width_px) && c.min_width_px < c.max_opening_px, "min_width_px",
            "non-negative and below max_opening_px", c.min_width_px);
    require(non_negative(c.contact_length_m), "contact_length_m", "non-negative and finite", c.contact_length_m);
    require(non_negative(c.contact_length_px) && c.contact_length_px <= 1e5, "contact_length_px", "in [0, 1e5]",
            c.contact_length_px);
    require(positive(c.max_surface_slope) && c.max_surface_slope <= M_PI / 2, "max_surface_slope",
            "in (0, pi/2] radians", c.max_surface_slope);
    require(positive(c.flatness_tolerance_m), "flatness_tolerance_m", "positive and finite", c.flatness_tolerance_m);
    if (c.object_test != ObjectTest::color && c.object_test != ObjectTest::foreground) {
        throw std::invalid_argument("config: object_test is not one of color, foreground");
    }
    for (const HueRange& h : c.object_hues) {
        require(non_negative(h.lo_deg) && h.lo_deg <= 360.0, "object_hues lo_deg", "in [0, 360]", h.lo_deg);
        require(non_negative(h.hi_deg) && h.hi_deg <= 360.0, "object_hues hi_deg", "in [0, 360]", h.hi_deg);
    }
    require(unit(c.min_saturation), "min_saturation", "in [0, 1]", c.min_saturation);
    require(unit(c.min_value), "min_value", "in [0, 1]", c.min_value);
    require(positive(c.foreground_min_height_m), "foreground_min_height_m", "positive and finite",
            c.foreground_min_height_m);
    require(positive(c.similarity_radius_m), "similarity_radius_m", "positive and finite", c.similarity_radius_m);
    require(positive(c.similarity_radius_px) && c.similarity_radius_px <= 1e5, "similarity_radius_px", "in (0, 1e5]",
            c.similarity_radius_px);
    require(positive(c.similarity_angle_tolerance) && c.similarity_angle_tolerance <= M_PI / 2,
            "similarity_angle_tolerance", "in (0, pi/2] radians", c.similarity_angle_tolerance);
    require(non_negative(c.similarity_width_tolerance_m), "similarity_width_tolerance_m", "non-negative and finite",
            c.similarity_width_tolerance_m);
    require(non_negative(c.similarity_width_tolerance_px), "similarity_width_tolerance_px", "non-negative and finite",
            c.similarity_width_tolerance_px);
    require(non_negative(c.range_weight), "range_weight", "non-negative and finite", c.range_weight);
    require(c.grasps_per_object >= 0, "grasps_per_object", "non-negative", c.grasps_per_object);
    require(c.min_object_area_px >= 1, "min_object_area_px", "at least 1", c.min_object_area_px);
    require(positive(c.max_object_size_m), "max_object_size_m", "positive and finite", c.max_object_size_m);
    require(positive(c.max_object_size_px), "max_object_size_px", "positive and finite", c.max_object_size_px);
    require(positive(c.container_wall_m), "container_wall_m", "positive and finite", c.container_wall_m);
    require(c.max_pixels >= 1, "max_pixels", "at least 1", c.max_pixels);
    // The gripper: a pad wider than the opening, a finger of no thickness or a closing depth of
    // zero describe no gripper that fits anything.
    require(positive(c.finger_pad_width_m) && c.finger_pad_width_m <= c.max_opening_m, "finger_pad_width_m",
            "positive and at most max_opening_m (the pad is wider than the opening)", c.finger_pad_width_m);
    require(positive(c.finger_thickness_m), "finger_thickness_m", "positive and finite", c.finger_thickness_m);
    require(positive(c.finger_depth_m), "finger_depth_m", "positive and finite (metres below the contacts)",
            c.finger_depth_m);
    require(positive(c.finger_length_m) && c.finger_length_m >= c.finger_depth_m, "finger_length_m",
            "positive, finite and at least finger_depth_m (the tips reach below the contacts)", c.finger_length_m);
    require(non_negative(c.palm_width_m), "palm_width_m", "non-negative and finite (0: no palm)", c.palm_width_m);
    require(non_negative(c.approach_distance_m) && c.approach_distance_m <= 10.0, "approach_distance_m", "in [0, 10] m",
            c.approach_distance_m);
    require(positive(c.min_closing_depth_m) && c.min_closing_depth_m <= c.finger_depth_m, "min_closing_depth_m",
            "positive and at most finger_depth_m", c.min_closing_depth_m);
    require(non_negative(c.clearance_margin_m), "clearance_margin_m", "non-negative and finite", c.clearance_margin_m);
    require(non_negative(c.lateral_margin_m), "lateral_margin_m", "non-negative and finite", c.lateral_margin_m);
    require(positive(c.finger_pad_width_px) && c.finger_pad_width_px <= c.max_opening_px, "finger_pad_width_px",
            "positive and at most max_opening_px (the pad is wider than the opening)", c.finger_pad_width_px);
    require(positive(c.finger_thickness_px) && c.finger_thickness_px <= 1e5, "finger_thickness_px", "in (0, 1e5]",
            c.finger_thickness_px);
    require(non_negative(c.clearance_margin_px) && c.clearance_margin_px <= 1e5, "clearance_margin_px", "in [0, 1e5]",
            c.clearance_margin_px);
}

}  // namespace graspfind
