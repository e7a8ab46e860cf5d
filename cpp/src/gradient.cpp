#include "graspfind/gradient.hpp"

#include <cmath>

namespace graspfind {
namespace {

template <typename T>
void gradient_rows(const DepthView& depth, Gradient& g) {
    const int rows = depth.rows;
    const int cols = depth.cols;
    const auto* base = static_cast<const unsigned char*>(depth.data);
    auto at = [&](int r, int c) -> double {
        return static_cast<double>(*reinterpret_cast<const T*>(base + r * depth.row_stride + c * depth.col_stride));
    };
    for (int r = 1; r + 1 < rows; ++r) {
        float* gx = g.gx.ptr<float>(r);
        float* gy = g.gy.ptr<float>(r);
        float* mag = g.magnitude.ptr<float>(r);
        for (int c = 1; c + 1 < cols; ++c) {
            const double left = at(r, c - 1), right = at(r, c + 1);
            const double up = at(r - 1, c), down = at(r + 1, c);
            // NaN fails every comparison, so valid_depth rejects it with 0, inf and negatives.
            if (!(valid_depth(left) && valid_depth(right) && valid_depth(up) && valid_depth(down) &&
                  valid_depth(at(r, c)))) {
                continue;
            }
            const double dx = (right - left) / 2.0;
            const double dy = (up - down) / 2.0;
            gx[c] = static_cast<float>(dx);
            gy[c] = static_cast<float>(dy);
            mag[c] = static_cast<float>(std::hypot(dx, dy));
        }
    }
}

}  // namespace

Gradient depth_gradient(const DepthView& depth, bool with_direction) {
    Gradient g;
    g.gx = cv::Mat1f(depth.rows, depth.cols, 0.0f);
    g.gy = cv::Mat1f(depth.rows, depth.cols, 0.0f);
    g.magnitude = cv::Mat1f(depth.rows, depth.cols, 0.0f);
    if (depth.type == DepthType::float32) {
        gradient_rows<float>(depth, g);
    } else {
        gradient_rows<double>(depth, g);
    }
    if (with_direction) {
        g.direction = cv::Mat1f(depth.rows, depth.cols, 0.0f);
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
    return g;
}

}  // namespace graspfind
