// Depth and RGB images built in the test: a table seen from above with boxes on it.
#pragma once

#include "graspfind/types.hpp"

#include <cmath>
#include <cstdint>
#include <vector>

namespace graspfind::test {

struct Box {
    double u = 0.0, v = 0.0;              //!< centre, pixels
    double size_u = 40.0, size_v = 40.0;  //!< side lengths along its own axes, pixels
    double yaw = 0.0;                     //!< rad, rotation of its axes in the image (v down)
    double height_m = 0.05;
    std::uint8_t r = 255, g = 128, b = 0;  //!< orange
    bool round = false;                    //!< an upright cylinder: the ellipse inscribed in the sides
};

struct Scene {
    int rows = 120, cols = 160;
    double table_depth_m = 0.6;
    double tilt_du = 0.0, tilt_dv = 0.0;  //!< depth change of the table per pixel in u and v
    std::vector<Box> boxes;

    std::vector<float> depth;
    std::vector<std::uint8_t> rgb;

    //! Whether pixel (u, v) lies on box b's top face.
    static bool inside(const Box& b, double u, double v) {
        const double du = u - b.u, dv = v - b.v;
        const double a = du * std::cos(b.yaw) + dv * std::sin(b.yaw);
        const double c = -du * std::sin(b.yaw) + dv * std::cos(b.yaw);
        if (b.round) return (a * a) / (b.size_u * b.size_u / 4) + (c * c) / (b.size_v * b.size_v / 4) <= 1.0;
        return std::abs(a) <= b.size_u / 2 && std::abs(c) <= b.size_v / 2;
    }

    Scene& render() {
        depth.assign(static_cast<std::size_t>(rows * cols), 0.0f);
        rgb.assign(static_cast<std::size_t>(rows * cols * 3), 128);  // grey table
        for (int v = 0; v < rows; ++v) {
            for (int u = 0; u < cols; ++u) {
                const std::size_t i = static_cast<std::size_t>(v * cols + u);
                double z = table_depth_m + tilt_du * u + tilt_dv * v;
                for (const Box& b : boxes) {
                    if (!inside(b, u, v)) continue;
                    z -= b.height_m;
                    rgb[3 * i] = b.r;
                    rgb[3 * i + 1] = b.g;
                    rgb[3 * i + 2] = b.b;
                    break;
                }
                depth[i] = static_cast<float>(z);
            }
        }
        return *this;
    }

    DepthView depth_view() const { return view_of(depth, rows, cols); }
    RgbView rgb_view() const { return view_of(rgb, rows, cols); }
    float& at(int u, int v) { return depth[static_cast<std::size_t>(v * cols + u)]; }
};

// A camera whose focal length makes `px_per_m` pixels a metre at `depth_m`.
inline Camera camera_for(const Scene& s, double fx = 500.0) {
    return Camera{fx, fx, (s.cols - 1) / 2.0, (s.rows - 1) / 2.0};
}

}  // namespace graspfind::test
