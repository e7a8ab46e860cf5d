#include "graspfind/depth.hpp"
#include "graspfind/gradient.hpp"
#include "graspfind/simd.hpp"

#include "scenes.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <string>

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

namespace {

// The stage as first written, pixel by pixel through DepthView::at, double arithmetic and
// std::hypot: the fast paths must give these floats to the bit.
Gradient reference_gradient(const DepthView& depth) {
    Gradient g;
    g.gx = cv::Mat1f(depth.rows, depth.cols, 0.0f);
    g.gy = cv::Mat1f(depth.rows, depth.cols, 0.0f);
    g.magnitude = cv::Mat1f(depth.rows, depth.cols, 0.0f);
    for (int r = 1; r + 1 < depth.rows; ++r) {
        for (int c = 1; c + 1 < depth.cols; ++c) {
            const double left = depth.at(r, c - 1), right = depth.at(r, c + 1);
            const double up = depth.at(r - 1, c), down = depth.at(r + 1, c);
            if (!(valid_depth(left) && valid_depth(right) && valid_depth(up) && valid_depth(down) &&
                  valid_depth(depth.at(r, c)))) {
                continue;
            }
            const double dx = (right - left) / 2.0, dy = (up - down) / 2.0;
            g.gx(r, c) = static_cast<float>(dx);
            g.gy(r, c) = static_cast<float>(dy);
            g.magnitude(r, c) = static_cast<float>(std::hypot(dx, dy));
        }
    }
    return g;
}

bool same_bits(const cv::Mat1f& a, const cv::Mat1f& b) {
    return a.size() == b.size() && a.isContinuous() && b.isContinuous() &&
           std::memcmp(a.data, b.data, a.total() * sizeof(float)) == 0;
}

// The interior pixels whose reference magnitude reaches `threshold`, in raster order.
std::vector<int> reference_edges(const Gradient& g, float threshold) {
    std::vector<int> edges;
    for (int r = 1; r + 1 < g.magnitude.rows; ++r)
        for (int c = 1; c + 1 < g.magnitude.cols; ++c)
            if (g.magnitude(r, c) >= threshold) edges.push_back(r * g.magnitude.cols + c);
    return edges;
}

// find_edges at the report's threshold, at thresholds so small that no bound applies, and at
// thresholds equal to magnitudes that occur (where >= decides on exact equality).
void expect_reference_edges(const DepthView& view, const Gradient& slow, const std::string& what) {
    std::vector<float> thresholds = {0.015f, 1e-3f, 1e-20f, 1e-45f, 3e38f};
    for (int r = 1; r + 1 < view.rows; r += 7)
        for (int c = 1; c + 1 < view.cols; c += 11)
            if (slow.magnitude(r, c) > 0.0f) thresholds.push_back(slow.magnitude(r, c));
    std::vector<int> edges;
    for (const float t : thresholds) {
        find_edges(view, t, edges);
        EXPECT_EQ(edges, reference_edges(slow, t)) << what << ": edges at threshold " << t;
    }
}

// GradientTiles read through windows at random places (the border included) equal the
// reference's gx and gy inside every window required, after any order of requests.
void expect_reference_tiles(const DepthView& view, const Gradient& slow, const std::string& what) {
    GradientTiles tiles;
    tiles.reset(view);
    std::mt19937 rng(7);
    for (int i = 0; i < 40; ++i) {
        const int r0 = static_cast<int>(rng() % static_cast<unsigned>(view.rows)) - 2;
        const int c0 = static_cast<int>(rng() % static_cast<unsigned>(view.cols)) - 2;
        const int r1 = r0 + static_cast<int>(rng() % 5), c1 = c0 + static_cast<int>(rng() % 5);
        tiles.require(r0, r1, c0, c1);
        for (int r = std::max(r0, 0); r <= std::min(r1, view.rows - 1); ++r) {
            for (int c = std::max(c0, 0); c <= std::min(c1, view.cols - 1); ++c) {
                const Gradient& g = tiles.planes();
                ASSERT_TRUE(std::memcmp(&g.gx(r, c), &slow.gx(r, c), 4) == 0 &&
                            std::memcmp(&g.gy(r, c), &slow.gy(r, c), 4) == 0)
                    << what << ": tiles at (" << r << ", " << c << ")";
            }
        }
    }
    tiles.require(0, view.rows - 1, 0, view.cols - 1);  // the whole image: the reference planes
    EXPECT_TRUE(same_bits(tiles.planes().gx, slow.gx) && same_bits(tiles.planes().gy, slow.gy))
        << what << ": all tiles";
    EXPECT_TRUE(tiles.planes().magnitude.empty()) << what << ": tiles keep no magnitude";
}

// depth_gradient's planes, find_edges and GradientTiles, each against the reference.
void expect_reference(const DepthView& view, const std::string& what) {
    const Gradient fast = depth_gradient(view, false);
    const Gradient slow = reference_gradient(view);
    EXPECT_TRUE(same_bits(fast.gx, slow.gx)) << what << ": gx";
    EXPECT_TRUE(same_bits(fast.gy, slow.gy)) << what << ": gy";
    EXPECT_TRUE(same_bits(fast.magnitude, slow.magnitude)) << what << ": magnitude";
    expect_reference_edges(view, slow, what);
    expect_reference_tiles(view, slow, what);
}

// Depths spread over many binades, with every kind of invalid reading sprinkled in.
template <typename T>
std::vector<T> random_depth(int rows, int cols, std::uint32_t seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    const T invalid[] = {T(0),
                         T(-0.3),
                         std::numeric_limits<T>::quiet_NaN(),
                         std::numeric_limits<T>::infinity(),
                         -std::numeric_limits<T>::infinity(),
                         T(2e30)};
    std::vector<T> d(static_cast<std::size_t>(rows * cols));
    for (auto& z : d) {
        const double pick = unit(rng);
        if (pick < 0.05) {
            z = invalid[rng() % 6];
        } else if (pick < 0.5) {
            z = static_cast<T>(0.5 + 0.1 * unit(rng));  // a table and boxes
        } else {
            z = static_cast<T>(std::ldexp(unit(rng) + 0.5, static_cast<int>(rng() % 200) - 140));
        }
    }
    return d;
}

}  // namespace

TEST(DepthGradient, FastPathsMatchTheReferenceToTheBitOnRandomDepth) {
    for (std::uint32_t seed = 1; seed <= 8; ++seed) {
        const int rows = 17 + static_cast<int>(seed), cols = 30 + 3 * static_cast<int>(seed);  // odd tails
        const auto d32 = random_depth<float>(rows, cols, seed);
        const auto d64 = random_depth<double>(rows, cols, seed);
        expect_reference(view_of(d32, rows, cols), "float32 seed " + std::to_string(seed));
        expect_reference(view_of(d64, rows, cols), "float64 seed " + std::to_string(seed));
    }
}

TEST(DepthGradient, FastPathsMatchTheReferenceToTheBitOnARenderedScene) {
    test::Scene s;
    s.rows = 120;
    s.cols = 161;
    s.tilt_du = 1e-4;
    s.tilt_dv = -3e-5;
    s.boxes = {{50, 60, 40, 30, 0.3}, {120, 50, 20, 50, -0.7, 0.03}};
    s.render();
    s.at(10, 10) = 0.0f;
    s.at(80, 90) = std::numeric_limits<float>::quiet_NaN();
    expect_reference(s.depth_view(), "float32 scene");
    const std::vector<double> d64(s.depth.begin(), s.depth.end());
    expect_reference(view_of(d64, s.rows, s.cols), "float64 scene");
}

TEST(DepthGradient, FastPathsMatchTheReferenceWhereTheMagnitudeIsAFloatMidpoint) {
    // dx, dy from Pythagorean triples (p^2 - q^2, 2pq, p^2 + q^2) whose hypotenuse is an odd
    // 25-bit integer: hypot is then exactly halfway between two floats, the case where a
    // different rounding of the magnitude would show.
    const int rows = 3, cols = 64;
    std::vector<double> d(static_cast<std::size_t>(rows * cols), 1.0);
    for (int c = 1; c + 1 < cols; c += 2) {
        const double p = 4096.0 + c, q = 2.0 * (1 + c % 7);  // p odd, q even: hypotenuse odd
        const double a = p * p - q * q, b = 2.0 * p * q, scale = 0x1p-30;
        d[static_cast<std::size_t>(cols + c - 1)] = 1.0 - a * scale;
        d[static_cast<std::size_t>(cols + c + 1)] = 1.0 + a * scale;
        d[static_cast<std::size_t>(c)] = 1.0 + b * scale;
        d[static_cast<std::size_t>(2 * cols + c)] = 1.0 - b * scale;
    }
    expect_reference(view_of(d, rows, cols), "midpoints");
}

TEST(DepthGradient, FastPathsMatchTheReferenceOnRowsWithPaddingAndOnSlices) {
    // Rows padded to a longer stride (a numpy slice of a wider image), and a column slice.
    const int rows = 9, cols = 21, stride = 32;
    const auto wide = random_depth<float>(rows, stride, 99);
    const DepthView padded{wide.data(), rows, cols, stride * 4, 4, DepthType::float32};
    const DepthView every_other{wide.data(), rows, stride / 2, stride * 4, 8, DepthType::float32};
    expect_reference(padded, "padded rows");
    expect_reference(every_other, "every other column");
}

TEST(FindEdges, ImagesWithNoInteriorHaveNoEdges) {
    std::vector<float> d(2 * 7, 0.5f);
    d[3] = 0.9f;
    std::vector<int> edges = {42};
    find_edges(view_of(d, 2, 7), 1e-45f, edges);
    EXPECT_TRUE(edges.empty());
    find_edges(view_of(d, 7, 2), 1e-45f, edges);
    EXPECT_TRUE(edges.empty());
}

TEST(FindEdges, AStepIsFoundOnBothSidesAndNowhereElse) {
    // A 10 cm step between columns 19 and 20: central differences of 5 cm at columns 19 and 20.
    const int rows = 6, cols = 40;
    std::vector<float> d(static_cast<std::size_t>(rows * cols), 0.6f);
    for (int r = 0; r < rows; ++r)
        for (int c = 20; c < cols; ++c) d[static_cast<std::size_t>(r * cols + c)] = 0.5f;
    std::vector<int> edges;
    find_edges(view_of(d, rows, cols), 0.015f, edges);
    std::vector<int> expected;
    for (int r = 1; r + 1 < rows; ++r) expected.insert(expected.end(), {r * cols + 19, r * cols + 20});
    EXPECT_EQ(edges, expected);
}

// keep_steps on find_edges' list of a frame at the report's threshold.
std::vector<int> steps_of(const test::Scene& s, float threshold = 0.015f) {
    std::vector<int> edges;
    find_edges(s.depth_view(), threshold, edges);
    keep_steps(s.depth_view(), threshold, edges);
    return edges;
}

TEST(KeepSteps, AGrazingPlaneHasNoStepWhereverItsGradientPassesTheThreshold) {
    test::Scene s;  // a table 2 cm deeper every pixel down: 20 mm/px, above the 15 mm/px threshold
    s.tilt_dv = 0.02;
    s.tilt_du = 0.004;
    s.render();
    std::vector<int> edges;
    find_edges(s.depth_view(), 0.015f, edges);
    EXPECT_GT(edges.size(), 10000u);
    EXPECT_TRUE(steps_of(s).empty());
}

TEST(KeepSteps, OnASensorsFrameDropsWhatTheNoiseAtItsOwnDepthExplainsAndKeepsTheBoxsSteps) {
    // A table receding from 0.6 m to 1.2 m with a 5 cm box near its top, under axial noise of
    // 4 mm at 1 m (z^2): 1.4 mm at the top, 5.8 mm at the bottom, where a 7.5 mm/px threshold set
    // for the top passes the noise's own gradients.
    test::Scene s;
    s.tilt_dv = 0.005;
    s.boxes.push_back({80.0, 30.0, 40.0, 30.0, 0.0, 0.05});
    s.render();
    const double sigma_1m = 0.004;
    std::mt19937 rng(3);
    std::normal_distribution<double> unit(0.0, 1.0);
    for (float& z : s.depth) z = static_cast<float>(z + sigma_1m * z * z * unit(rng));
    const auto away_from_the_box = [&](const std::vector<int>& edges) {
        return std::count_if(edges.begin(), edges.end(), [&](int e) {
            const int u = e % s.cols, v = e / s.cols;
            return std::abs(u - 80) > 22 || std::abs(v - 30) > 17;
        });
    };
    const float threshold = 0.0075f;
    std::vector<int> plain, floored;
    find_edges(s.depth_view(), threshold, plain);
    floored = plain;
    keep_steps(s.depth_view(), threshold, plain);
    keep_steps(s.depth_view(), threshold, floored, sigma_1m);
    // What the floor is for: some 960 of the table's 19,000 pixels. With it a few dozen stay, the
    // tail past 3 sigma of a step part that also carries the noise of the slope it subtracts.
    EXPECT_GT(away_from_the_box(plain), 500);
    EXPECT_LT(away_from_the_box(floored), away_from_the_box(plain) / 20);
    // The box's left and right sides (v 16..44) keep a step on every row.
    for (int v = 16; v <= 44; ++v) {
        for (const int side : {60, 100}) {
            const bool kept = std::any_of(floored.begin(), floored.end(),
                                          [&](int e) { return e / s.cols == v && std::abs(e % s.cols - side) <= 1; });
            EXPECT_TRUE(kept) << "row " << v << " side " << side;
        }
    }
}

TEST(KeepSteps, ABoxOnAGrazingPlaneKeepsItsStepsOnBothSides) {
    test::Scene s;
    s.tilt_dv = 0.02;
    s.boxes.push_back({80.0, 60.0, 40.0, 30.0, 0.0, 0.1});
    s.render();
    std::vector<int> edges;
    find_edges(s.depth_view(), 0.015f, edges);
    const std::vector<int> steps = steps_of(s);
    ASSERT_FALSE(steps.empty());
    EXPECT_LT(steps.size() * 5, edges.size());  // the plane's edges are gone
    // What stays lies on the box's outline or within kSlopeOffsetPx of it, where the plane's pixel
    // reads the step on one side: a band the search rejects, not the whole plane.
    const auto near = [](int x, int line) { return std::abs(x - line) <= kSlopeOffsetPx + 1; };
    for (const int e : steps) {
        const int u = e % s.cols, v = e / s.cols;
        const bool across_u = (near(u, 60) || near(u, 100)) && near(std::clamp(v, 45, 75), v);
        const bool across_v = (near(v, 45) || near(v, 75)) && near(std::clamp(u, 60, 100), u);
        EXPECT_TRUE(across_u || across_v) << "a step at (" << u << ", " << v << ")";
    }
    for (const int u : {59, 60, 100, 101}) {  // the left and right sides, each on both of its pixels
        EXPECT_NE(std::find(steps.begin(), steps.end(), 60 * s.cols + u), steps.end()) << "u = " << u;
    }
}

TEST(KeepSteps, KeepsEveryEdgeOfBoxesOnAFlatTable) {
    test::Scene s;
    s.boxes.push_back({50.0, 60.0, 30.0, 40.0, 0.3, 0.05});
    s.boxes.push_back({115.0, 55.0, 25.0, 25.0, 0.0, 0.08, 255, 128, 0, true});
    s.render();
    std::vector<int> edges;
    find_edges(s.depth_view(), 0.015f, edges);
    ASSERT_FALSE(edges.empty());
    EXPECT_EQ(steps_of(s), edges);
}

TEST(KeepSteps, KeepsAStepThatASensorBlendedOverTwoPixels) {
    test::Scene s;
    s.boxes.push_back({80.0, 60.0, 40.0, 40.0, 0.0, 0.1});
    s.render();
    for (int v = 0; v < s.rows; ++v) {  // the box's right side as a ramp: 2 pixels between 0.5 and 0.6 m
        s.at(100, v) = 0.5333f;
        s.at(101, v) = 0.5667f;
    }
    const std::vector<int> steps = steps_of(s);
    for (const int u : {100, 101}) EXPECT_NE(std::find(steps.begin(), steps.end(), 60 * s.cols + u), steps.end());
}

TEST(KeepSteps, KeepsAnEdgeWhoseSurroundingsCannotBeRead) {
    // A 10 cm step between columns 79 and 80 with holes at columns 74-75 and 84-85: the differences
    // kSlopeOffsetPx to either side of both step pixels touch a hole, so no slope can be read and
    // the step stays, as it does where the slope can be read on one side only.
    test::Scene s;
    s.render();
    for (int v = 0; v < s.rows; ++v) {
        for (int u = 80; u < s.cols; ++u) s.at(u, v) -= 0.1f;
        for (const int u : {74, 75, 84, 85}) s.at(u, v) = 0.0f;
    }
    const std::vector<int> steps = steps_of(s);
    for (const int u : {79, 80}) EXPECT_NE(std::find(steps.begin(), steps.end(), 60 * s.cols + u), steps.end());
}

// A box 30 mm tall whose right side a sensor's filter spread into a ramp over seven pixels (the
// top's 0.57 m at column 100, the table's 0.6 m from 108: 3.75 mm a pixel), its left side sharp.
test::Scene box_with_a_spread_right_side(double height_m = 0.03) {
    test::Scene s;
    s.boxes.push_back({80.0, 60.0, 40.0, 40.0, 0.0, height_m});
    s.render();
    for (int v = 40; v <= 80; ++v) {
        for (int u = 101; u < 108; ++u) s.at(u, v) = static_cast<float>(0.6 - height_m * (108 - u) / 8.0);
    }
    return s;
}

// The columns of `edges` on row v.
std::vector<int> columns_on_row(const std::vector<int>& edges, int cols, int v) {
    std::vector<int> u;
    for (const int e : edges) {
        if (e / cols == v) u.push_back(e % cols);
    }
    return u;
}

TEST(AddBlendedSteps, AStepSpreadOverSevenPixelsIsFoundOncePerRowInItsMiddle) {
    const test::Scene s = box_with_a_spread_right_side();
    std::vector<int> edges;
    find_steps(s.depth_view(), 0.0075f, 0.0, edges);
    for (int v = 45; v <= 75; ++v) ASSERT_EQ(columns_on_row(edges, s.cols, v), (std::vector<int>{59, 60})) << v;
    const std::vector<int> before = edges;
    add_blended_steps(s.depth_view(), 0.0075f, 0.0, edges);
    // The rise over +-4 pixels peaks at the ramp's middle (the whole 30 mm, 15 mm its half); the
    // sharp side, found already, is not found again beside itself.
    for (int v = 45; v <= 75; ++v) EXPECT_EQ(columns_on_row(edges, s.cols, v), (std::vector<int>{59, 60, 104})) << v;
    EXPECT_TRUE(std::is_sorted(edges.begin(), edges.end()));
    EXPECT_TRUE(std::includes(edges.begin(), edges.end(), before.begin(), before.end()));
}

TEST(AddBlendedSteps, APlaneAsSteepAStepLowerThanTheFingersAndOneUnderTheNoiseAddNothing) {
    test::Scene plane;  // the ramp's 3.75 mm a pixel everywhere: a slope, no step
    plane.tilt_du = 0.00375;
    plane.render();
    std::vector<int> edges;
    add_blended_steps(plane.depth_view(), 0.0075f, 0.0, edges);
    EXPECT_TRUE(edges.empty());
    // A 10 mm step spread over seven pixels: its half rise, 5 mm, is under the threshold.
    edges.clear();
    add_blended_steps(box_with_a_spread_right_side(0.01).depth_view(), 0.0075f, 0.0, edges);
    EXPECT_EQ(std::count_if(edges.begin(), edges.end(), [](int e) { return e % 160 > 62; }), 0);
    // Noise of 20 mm at 1 m (6.5 mm at the top's 0.57 m): its 3 sigma floor, 19.5 mm, is above
    // the 15 mm of either side (only the corners, rising in both axes, pass it).
    edges.clear();
    add_blended_steps(box_with_a_spread_right_side().depth_view(), 0.0075f, 0.02, edges);
    EXPECT_EQ(std::count_if(edges.begin(), edges.end(), [](int e) { return e / 160 >= 45 && e / 160 <= 75; }), 0);
}

TEST(KeepRidges, ABlendedStepKeepsTheMiddleOfItsBandAndASharpOneBothSides) {
    // The box's right side blended over three pixels, as a stereo camera's window and its edge
    // filter blend it: 0.5 m on the box, 0.53125, 0.5625 and 0.59375 (dyadic, so the two middle
    // gradients tie exactly), the table at 0.6. Four pixels pass the threshold (gradients 16, 31,
    // 31 and 19 mm); the middle two stay. Its left side, a sharp step, keeps both of its pixels.
    test::Scene s;
    s.boxes.push_back({80.0, 60.0, 40.0, 40.0, 0.0, 0.1});
    s.render();
    for (int v = 0; v < s.rows; ++v) {
        if (!(s.at(99, v) < 0.55f)) continue;  // the box's rows only
        s.at(100, v) = 0.53125f;
        s.at(101, v) = 0.5625f;
        s.at(102, v) = 0.59375f;
    }
    std::vector<int> edges;
    find_steps(s.depth_view(), 0.0075f, 0.0, edges);
    const auto at_row_60 = [&](const std::vector<int>& list) {
        std::vector<int> u;
        for (const int e : list) {
            if (e / s.cols == 60) u.push_back(e % s.cols);
        }
        return u;
    };
    EXPECT_EQ(at_row_60(edges), (std::vector<int>{59, 60, 99, 100, 101, 102}));
    keep_ridges(s.depth_view(), edges, 0.004);
    EXPECT_EQ(at_row_60(edges), (std::vector<int>{59, 60, 100, 101}));
    // In order, and only what was there.
    EXPECT_TRUE(std::is_sorted(edges.begin(), edges.end()));
}

TEST(KeepRidges, ASharpStepKeepsItsNearPixelWhereTheNoiseMakesTheFarOneSteeper) {
    // The box's left side, a sharp step: the table's 0.6 m at column 59, the box's 0.5 m from 60.
    // A millimetre more depth two pixels out makes the table pixel's gradient the larger (50.5
    // against 50 mm); the box's pixel is the pair's contact and stays.
    test::Scene s;
    s.boxes.push_back({80.0, 60.0, 40.0, 40.0, 0.0, 0.1});
    s.render();
    ASSERT_LT(s.at(60, 60), 0.55f);
    ASSERT_GT(s.at(59, 60), 0.55f);
    s.at(58, 60) = 0.601f;
    std::vector<int> edges{60 * s.cols + 59, 60 * s.cols + 60};
    keep_ridges(s.depth_view(), edges, 0.004);
    EXPECT_EQ(edges, (std::vector<int>{60 * s.cols + 59, 60 * s.cols + 60}));
}

TEST(KeepRidges, KeepsAnEdgePixelWhoseGradientCannotBeRead) {
    test::Scene s;
    s.render();
    std::vector<int> edges{0, 5 * s.cols + 7};  // the corner pixel: no central difference
    s.at(8, 5) = 0.0f;                          // beside the second: none there either
    keep_ridges(s.depth_view(), edges, 0.004);
    EXPECT_EQ(edges, (std::vector<int>{0, 5 * s.cols + 7}));
}

TEST(GradientTiles, AResetForgetsTheLastFramesTiles) {
    const auto a = ramp(20, 40, 0.01, 0.0, 1.0), b = ramp(20, 40, 0.0, 0.02, 1.0);
    GradientTiles tiles;
    tiles.reset(view_of(a, 20, 40));
    tiles.require(5, 5, 5, 5);
    EXPECT_NEAR(tiles.planes().gx(5, 5), 0.01, 1e-7);
    tiles.reset(view_of(b, 20, 40));
    tiles.require(5, 5, 5, 5);
    EXPECT_FLOAT_EQ(tiles.planes().gx(5, 5), 0.0f);
    EXPECT_NEAR(tiles.planes().gy(5, 5), -0.02, 1e-7);
}

TEST(GradientTiles, ExponentRangeIsExactlyThatOfTheTilesAWindowTouches) {
    // Depth over many binades with invalid readings: gradients that are zero, subnormal, normal
    // and far apart in magnitude.
    const int rows = 37, cols = 70;  // partial tiles at the right and bottom
    for (std::uint32_t seed = 1; seed <= 4; ++seed) {
        const auto d = random_depth<float>(rows, cols, seed);
        const DepthView view = view_of(d, rows, cols);
        const Gradient slow = reference_gradient(view);
        const auto expected = [&](int r0, int r1, int c0, int c1) {  // over the tiles, from the reference
            GradientTiles::ExponentRange range;
            const int k = GradientTiles::kTileRows, w = GradientTiles::kTileCols;
            for (int r = r0 / k * k; r < std::min(rows, (r1 / k + 1) * k); ++r) {
                for (int c = c0 / w * w; c < std::min(cols, (c1 / w + 1) * w); ++c) {
                    for (const float value : {slow.gx(r, c), slow.gy(r, c)}) {
                        if (value == 0.0f) continue;
                        if (!std::isnormal(value)) range.unusual = true;
                        if (std::fpclassify(value) == FP_SUBNORMAL) continue;
                        std::uint32_t bits;
                        std::memcpy(&bits, &value, sizeof bits);
                        range.largest = std::max(range.largest, bits & 0x7F800000u);
                        range.smallest = std::min(range.smallest, bits & 0x7F800000u);
                    }
                }
            }
            return range;
        };
        for (const bool avx2 : {true, false}) {
            set_avx2_enabled(avx2);
            GradientTiles tiles;
            tiles.reset(view);
            std::mt19937 rng(seed);
            for (int i = 0; i < 60; ++i) {
                const int r0 = static_cast<int>(rng() % (rows - 4)), c0 = static_cast<int>(rng() % (cols - 4));
                tiles.require(r0, r0 + 4, c0, c0 + 4);
                const GradientTiles::ExponentRange got = tiles.exponent_range(r0, r0 + 4, c0, c0 + 4);
                const GradientTiles::ExponentRange want = expected(r0, r0 + 4, c0, c0 + 4);
                EXPECT_EQ(got.largest, want.largest) << "seed " << seed << " window " << r0 << ", " << c0;
                EXPECT_EQ(got.smallest, want.smallest) << "seed " << seed << " window " << r0 << ", " << c0;
                EXPECT_EQ(got.unusual, want.unusual) << "seed " << seed << " window " << r0 << ", " << c0;
            }
            set_avx2_enabled(true);
        }
    }
}
