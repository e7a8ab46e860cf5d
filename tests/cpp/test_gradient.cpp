#include "graspfind/gradient.hpp"

#include "scenes.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

using namespace graspfind;

namespace {

// depth(u, v) = a u + b v + c on a small image.
std::vector<double> ramp(int rows, int cols, double a, double b, double c) {
    std::vector<double> d(static_cast<std::size_t>(rows * cols));
    for (int v = 0; v < rows; ++v)
        for (int u = 0; u < cols; ++u) d[static_cast<std::size_t>(v * cols + u)] = a * u + b * v + c;
    return d;
}

}  // namespace

TEST(DepthGradient, RightAndUpArePositiveAsInTheReport) {
    // Depth grows to the right (a > 0) and downwards (b > 0): gx = a, gy = -b (up positive).
    const auto d = ramp(5, 6, 0.01, 0.02, 1.0);
    const Gradient g = depth_gradient(view_of(d, 5, 6));
    EXPECT_NEAR(g.gx(2, 3), 0.01, 1e-7);
    EXPECT_NEAR(g.gy(2, 3), -0.02, 1e-7);
    EXPECT_NEAR(g.magnitude(2, 3), std::hypot(0.01, 0.02), 1e-7);
    EXPECT_NEAR(g.direction(2, 3), std::atan2(-0.02, 0.01), 1e-6);
}

TEST(DepthGradient, CentralDifferenceOfAStepIsHalfTheStepOnBothSides) {
    std::vector<double> d(4 * 8, 1.0);
    for (int v = 0; v < 4; ++v)
        for (int u = 4; u < 8; ++u) d[static_cast<std::size_t>(v * 8 + u)] = 1.1;
    const Gradient g = depth_gradient(view_of(d, 4, 8));
    EXPECT_NEAR(g.gx(1, 3), 0.05, 1e-6);
    EXPECT_NEAR(g.gx(1, 4), 0.05, 1e-6);
    EXPECT_FLOAT_EQ(g.gx(1, 2), 0.0f);
    EXPECT_FLOAT_EQ(g.gx(1, 5), 0.0f);
}

TEST(DepthGradient, BorderPixelsHaveNoGradient) {
    const auto d = ramp(4, 5, 0.1, 0.1, 1.0);
    const Gradient g = depth_gradient(view_of(d, 4, 5));
    for (int u = 0; u < 5; ++u) {
        EXPECT_FLOAT_EQ(g.magnitude(0, u), 0.0f);
        EXPECT_FLOAT_EQ(g.magnitude(3, u), 0.0f);
    }
    for (int v = 0; v < 4; ++v) {
        EXPECT_FLOAT_EQ(g.magnitude(v, 0), 0.0f);
        EXPECT_FLOAT_EQ(g.magnitude(v, 4), 0.0f);
    }
}

TEST(DepthGradient, InvalidDepthNeverProducesAnEdge) {
    const double invalid[] = {0.0, -1.0, std::numeric_limits<double>::quiet_NaN(),
                              std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
    for (double bad : invalid) {
        auto d = ramp(7, 7, 0.0, 0.0, 1.0);
        d[3 * 7 + 3] = bad;
        const Gradient g = depth_gradient(view_of(d, 7, 7));
        for (int v = 0; v < 7; ++v) {
            for (int u = 0; u < 7; ++u) {
                EXPECT_TRUE(std::isfinite(g.magnitude(v, u)));
                EXPECT_FLOAT_EQ(g.magnitude(v, u), 0.0f) << "at " << u << "," << v << " next to " << bad;
            }
        }
    }
}

TEST(DepthGradient, Float32AndFloat64InputsAgree) {
    const auto d64 = ramp(6, 9, 0.003, -0.002, 0.7);
    const std::vector<float> d32(d64.begin(), d64.end());
    const Gradient a = depth_gradient(view_of(d64, 6, 9));
    const Gradient b = depth_gradient(view_of(d32, 6, 9));
    EXPECT_LT(cv::norm(a.magnitude, b.magnitude, cv::NORM_INF), 1e-6);
}

TEST(DepthGradient, StridedViewGivesTheSameResultAsContiguous) {
    // A Fortran-ordered copy: column stride one element, row stride `rows` elements.
    const int rows = 5, cols = 7;
    const auto d = ramp(rows, cols, 0.01, 0.03, 1.0);
    std::vector<double> fortran(d.size());
    for (int v = 0; v < rows; ++v)
        for (int u = 0; u < cols; ++u)
            fortran[static_cast<std::size_t>(u * rows + v)] = d[static_cast<std::size_t>(v * cols + u)];
    DepthView view{fortran.data(),
                   rows,
                   cols,
                   static_cast<std::ptrdiff_t>(sizeof(double)),
                   static_cast<std::ptrdiff_t>(sizeof(double)) * rows,
                   DepthType::float64};
    const Gradient a = depth_gradient(view_of(d, rows, cols));
    const Gradient b = depth_gradient(view);
    EXPECT_EQ(cv::norm(a.magnitude, b.magnitude, cv::NORM_INF), 0.0);
}

TEST(DepthGradient, WithoutDirectionLeavesTheDirectionPlaneEmpty) {
    const auto d = ramp(4, 4, 0.1, 0.0, 1.0);
    EXPECT_TRUE(depth_gradient(view_of(d, 4, 4), false).direction.empty());
}
