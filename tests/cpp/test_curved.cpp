// Grasps across curved bodies seen from above: the contacts lie on the body's occluding contour,
// where the surface runs along the view ray, and the surface between them rises to a crest.
#include "graspfind/pipeline.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

using namespace graspfind;

namespace {

constexpr int kRows = 200, kCols = 160;
constexpr double kTableM = 0.6;                                            // the table, square to the optical axis
const Camera kCamera{300.0, 300.0, (kCols - 1) / 2.0, (kRows - 1) / 2.0};  // 2 mm a pixel at the table

// A frame of the table with bodies lying along the image's v axis: `surface(x)` is, for the ray
// of pixel column u (x = (u - cx) / fx), the depth at which it meets them, or 0 where it meets
// none; they are kLengthM long, centred on the optical axis.
constexpr double kLengthM = 0.12;  // longer than the gripper opens: no grasp along the axis
std::vector<float> render(const std::function<double(double)>& surface) {
    std::vector<float> depth(static_cast<std::size_t>(kRows * kCols), static_cast<float>(kTableM));
    for (int v = 0; v < kRows; ++v) {
        for (int u = 0; u < kCols; ++u) {
            const double z = surface((u - kCamera.cx) / kCamera.fx);
            const double y = z * (v - kCamera.cy) / kCamera.fy;
            if (z > 0.0 && std::abs(y) <= kLengthM / 2)
                depth[static_cast<std::size_t>(v * kCols + u)] = static_cast<float>(z);
        }
    }
    return depth;
}

// Where the ray (x, ., 1) first meets a cylinder of radius r lying on the table with its axis
// along the camera's Y at X = x0: (t x - x0)^2 + (t - zc)^2 = r^2, the nearer root.
double lying_cylinder(double x, double x0, double r) {
    const double zc = kTableM - r;
    const double a = x * x + 1.0, b = -2.0 * (x * x0 + zc), c = x0 * x0 + zc * zc - r * r;
    const double disc = b * b - 4.0 * a * c;
    return disc < 0.0 ? 0.0 : (-b - std::sqrt(disc)) / (2.0 * a);
}

std::vector<Grasp> grasps_on(const std::vector<float>& depth) {
    const DepthView view = view_of(depth, kRows, kCols);
    return find_grasp(view, RgbView{}, kCamera, Config{}, 6);
}

std::vector<Candidate> candidates_on(const std::vector<float>& depth, const Config& config = Config{}) {
    return find_candidates(view_of(depth, kRows, kCols), RgbView{}, kCamera, config);
}

// Whether a grasp closes along the image's u axis, across bodies lying along v.
bool closes_across(const Candidate& c) {
    return std::abs(c.angle - M_PI / 2) < 0.2;
}

}  // namespace

TEST(CurvedBodies, ALyingCylinderIsGraspedAcrossItsBodyAtItsWidestLine) {
    const double r = 0.02;
    const auto grasps = grasps_on(render([&](double x) { return lying_cylinder(x, 0.0, r); }));
    ASSERT_FALSE(grasps.empty());
    for (const Grasp& g : grasps) {
        EXPECT_TRUE(closes_across(g)) << g.angle;
        ASSERT_TRUE(g.width_m && g.pose);
        EXPECT_NEAR(*g.width_m, 2.0 * r, 0.1 * 2.0 * r);
        // The contacts are the body's contour seen from above, within a pixel's rise (8.5 mm at
        // 2 mm a pixel) of its widest line, level with the axis; the fingertips, closing_depth_m
        // below them along the approach (the view here), reach past that line, so the pads close
        // on it and below, where they hold the body instead of squeezing it out.
        EXPECT_GT((*g.pose)(2, 3), kTableM - r - 0.01);
        EXPECT_GT((*g.pose)(2, 3) + g.closing_depth_m, kTableM - r + 0.005);
        EXPECT_TRUE(g.clearance_passed);
    }
}

// A lying cylinder of 1.5 cm rises less above the table at its contour than the seed's edge
// threshold (0.015 m a pixel, central differences: a 3 cm step) sees; with its edges found, it
// is grasped across as the larger one is.
TEST(CurvedBodies, ALyingCylinderOfTheSmallestRadiusIsGraspedAcrossWhereItsEdgesAreSeen) {
    const double r = 0.015;
    const auto depth = render([&](double x) { return lying_cylinder(x, 0.0, r); });
    Config low_edges;
    low_edges.edge_threshold = 0.008;
    const auto cands = candidates_on(depth, low_edges);
    EXPECT_GT(std::count_if(cands.begin(), cands.end(), closes_across), 20);
    for (const Candidate& c : cands) {
        if (closes_across(c)) {
            EXPECT_NEAR(c.width_px, 2.0 * r * kCamera.fx / (kTableM - r), 2.0);
        }
    }
}

namespace {

// A prism lying on its side with a ridge on top, faces 50 degrees from the table: as steep
// beside its contour as a cylinder, but plane up to its edges, where a pad would bear on the
// face at 50 degrees from the closing line, beyond the friction cone (26.6 degrees at 0.5).
// Its roof z = kTableM - h + |X| tan(50 deg), X = z x: solved for z.
std::vector<float> plane_roof() {
    const double h = 0.02, half_width = h / std::tan(50.0 * M_PI / 180.0);
    return render([&](double x) {
        const double z = (kTableM - h) / (1.0 - std::abs(x) * std::tan(50.0 * M_PI / 180.0));
        return std::abs(z * x) <= half_width ? z : 0.0;
    });
}

}  // namespace

TEST(CurvedBodies, APlaneRoofIsNoCurvedBodyAndGetsNoGraspAcross) {
    const auto cands = candidates_on(plane_roof());
    EXPECT_EQ(std::count_if(cands.begin(), cands.end(), closes_across), 0);
}

TEST(CurvedBodies, TwoLyingCylindersSideBySideAreNotGraspedAsOne) {
    const double r = 0.02;
    const auto cands = candidates_on(render([&](double x) {
        const double a = lying_cylinder(x, -r, r), b = lying_cylinder(x, r, r);
        return a > 0.0 && b > 0.0 ? std::min(a, b) : std::max(a, b);
    }));
    const double one_body_px = 2.0 * r * kCamera.fx / (kTableM - r);
    for (const Candidate& c : cands) {
        if (closes_across(c)) {
            EXPECT_LT(c.width_px, 1.25 * one_body_px) << c.center.transpose();
        }
    }
}

namespace {

// What a stereo sensor makes of a frame (round_section, search.cpp): each body pixel the mean of
// the body within three columns, as a matching window blends it, so the fall to each contour is
// cut short over its last pixels; and a deterministic +-0.3 mm of noise everywhere, so the frame
// reads as a sensor's.
std::vector<float> as_a_stereo_sensor_sees(const std::vector<float>& depth) {
    constexpr int kWindow = 3;
    std::vector<float> out = depth;
    const auto on_body = [&](int v, int u) { return depth[static_cast<std::size_t>(v * kCols + u)] < kTableM - 1e-3; };
    for (int v = 0; v < kRows; ++v) {
        for (int u = 0; u < kCols; ++u) {
            if (!on_body(v, u)) continue;
            double sum = 0.0;
            int n = 0;
            for (int x = std::max(0, u - kWindow); x <= std::min(kCols - 1, u + kWindow); ++x) {
                if (on_body(v, x)) {
                    sum += depth[static_cast<std::size_t>(v * kCols + x)];
                    ++n;
                }
            }
            out[static_cast<std::size_t>(v * kCols + u)] = static_cast<float>(sum / n);
        }
    }
    for (int v = 0; v < kRows; ++v) {
        for (int u = 0; u < kCols; ++u) {
            const int step = (u * 7919 + v * 104729) % 13 - 6;
            out[static_cast<std::size_t>(v * kCols + u)] += static_cast<float>(0.0003 * step / 6.0);
        }
    }
    return out;
}

}  // namespace

// The chords at the blurred contour run along the closing line, as on a face seen square; the
// section across the body is still a circle the contours' rays touch.
TEST(CurvedBodies, ALyingCylinderAStereoSensorBlurredAtItsContoursIsStillGraspedAcross) {
    const double r = 0.03;
    const auto frame = as_a_stereo_sensor_sees(render([&](double x) { return lying_cylinder(x, 0.0, r); }));
    const auto cands = candidates_on(frame);
    const double body_px = 2.0 * r * kCamera.fx / (kTableM - r);
    const auto across = std::count_if(cands.begin(), cands.end(), [&](const Candidate& c) {
        return closes_across(c) && std::abs(c.width_px - body_px) < 4.0;
    });
    EXPECT_GT(across, 20);
    // No minimum width (allowed: 0) leaves no bound on how soon a body must rise, and no overflow.
    Config no_minimum;
    no_minimum.min_width_m = 0.0;
    const auto unbounded = candidates_on(frame, no_minimum);
    EXPECT_GE(std::count_if(unbounded.begin(), unbounded.end(), closes_across), across);
}

TEST(CurvedBodies, APlaneRoofAStereoSensorBlurredIsStillNoCurvedBody) {
    const auto cands = candidates_on(as_a_stereo_sensor_sees(plane_roof()));
    EXPECT_EQ(std::count_if(cands.begin(), cands.end(), closes_across), 0);
}
