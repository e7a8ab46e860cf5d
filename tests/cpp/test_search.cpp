#include "graspfind/pipeline.hpp"
#include "graspfind/search.hpp"

#include "graspfind/gradient.hpp"
#include "graspfind/objects.hpp"

#include "scenes.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <tuple>
#include <limits>
#include <vector>

using namespace graspfind;
using graspfind::test::Box;
using graspfind::test::Scene;

namespace {

double angle_mod_pi_distance(double a, double b) {
    const double d = std::fmod(std::abs(a - b), M_PI);
    return std::min(d, M_PI - d);
}

// How many candidates close along the box's axis at angle `axis` (grasp-angle convention).
int count_near_axis(const std::vector<Candidate>& cands, double axis, double tol = 0.15) {
    int n = 0;
    for (const Candidate& c : cands) n += angle_mod_pi_distance(c.angle, axis) <= tol ? 1 : 0;
    return n;
}

// Both axes of a box square to the image, each by more than 20 candidates.
void expect_both_axes_of_an_upright_box(const std::vector<Candidate>& cands) {
    EXPECT_GT(count_near_axis(cands, 0.0), 20);
    EXPECT_GT(count_near_axis(cands, M_PI / 2), 20);
}

Scene one_box(double yaw = 0.0) {
    Scene s;
    s.boxes.push_back(Box{80.0, 60.0, 40.0, 40.0, yaw});
    s.render();
    return s;
}

}  // namespace

TEST(GraspAngle, FollowsTheReportsFormula) {
    // Closing horizontally on screen: pi/2. Vertically: 0. Diagonal up-right (du > 0, dv < 0): pi/4.
    EXPECT_NEAR(grasp_angle(1.0, 0.0), M_PI / 2, 1e-12);
    EXPECT_NEAR(grasp_angle(-1.0, 0.0), M_PI / 2, 1e-12);
    EXPECT_NEAR(grasp_angle(0.0, 1.0), 0.0, 1e-12);
    EXPECT_NEAR(grasp_angle(0.0, -1.0), 0.0, 1e-12);
    EXPECT_NEAR(grasp_angle(1.0, -1.0), M_PI / 4, 1e-12);
    for (double t = -3.2; t < 3.2; t += 0.1) {
        const double a = grasp_angle(std::cos(t), std::sin(t));
        EXPECT_GE(a, 0.0);
        EXPECT_LT(a, M_PI);
        // The jaws close along (sin(angle), -cos(angle)), up to sign.
        EXPECT_NEAR(std::abs(std::sin(a) * std::sin(t) + std::cos(a) * std::cos(t)), 0.0, 1e-9);
    }
}

TEST(FindCandidates, FindsBothAntipodalAxesOfABox) {
    const Scene s = one_box();
    const auto cands = find_candidates(s.depth_view(), s.rgb_view(), std::nullopt, Config{});
    ASSERT_FALSE(cands.empty());
    expect_both_axes_of_an_upright_box(cands);
    for (const Candidate& c : cands) {
        EXPECT_TRUE(Scene::inside(s.boxes[0], c.center.x(), c.center.y()));
        EXPECT_TRUE(Scene::inside(s.boxes[0], c.p1.x(), c.p1.y())) << "contacts lie on the object";
        EXPECT_TRUE(Scene::inside(s.boxes[0], c.p2.x(), c.p2.y()));
        EXPECT_EQ(c.object_id, 1);
    }
}

// The default pad patch (contact_length_m, 8 mm: 8 px at this camera's 1 mm a pixel) still
// rejects corners: no contact sits within 2 pixels of one, square or rotated, and the box's sides
// are grasped up to a few pixels from their ends.
TEST(FindCandidates, TheDefaultPadPatchRejectsContactsAtABoxsCorners) {
    for (const double yaw : {0.0, 0.3, M_PI / 4}) {
        Scene s = one_box(yaw);
        const Camera camera = camera_for(s, 500.0 / 0.9);  // 1 mm a pixel on the top face at 0.55 m
        const auto cands = find_candidates(s.depth_view(), RgbView{}, camera, Config{});
        ASSERT_GT(cands.size(), 20u) << yaw;
        const Box& b = s.boxes[0];
        std::vector<Eigen::Vector2d> corners;  // from the box's own axes (Scene::inside's rotation)
        for (const double cu : {-1.0, 1.0}) {
            for (const double cv : {-1.0, 1.0}) {
                const double a = cu * b.size_u / 2, d = cv * b.size_v / 2;
                corners.emplace_back(b.u + a * std::cos(yaw) - d * std::sin(yaw),
                                     b.v + a * std::sin(yaw) + d * std::cos(yaw));
            }
        }
        double nearest = HUGE_VAL;
        for (const Candidate& c : cands) {
            for (const Eigen::Vector2i& p : {c.p1, c.p2}) {
                for (const Eigen::Vector2d& corner : corners) {
                    nearest = std::min(nearest, (p.cast<double>() - corner).norm());
                }
            }
        }
        EXPECT_GT(nearest, 2.0) << yaw;
        EXPECT_LT(nearest, 8.0) << yaw;
    }
}

TEST(FindCandidates, WidthIsTheContactDistanceAndCentreTheMidpoint) {
    const Scene s = one_box();
    for (const Candidate& c : find_candidates(s.depth_view(), s.rgb_view(), std::nullopt, Config{})) {
        const Eigen::Vector2d d = (c.p2 - c.p1).cast<double>();
        EXPECT_DOUBLE_EQ(c.width_px, d.norm());
        EXPECT_DOUBLE_EQ(c.center.x(), (c.p1.x() + c.p2.x()) / 2.0);
        EXPECT_DOUBLE_EQ(c.center.y(), (c.p1.y() + c.p2.y()) / 2.0);
        EXPECT_DOUBLE_EQ(c.angle, grasp_angle(d.x(), d.y()));
        if (angle_mod_pi_distance(c.angle, 0.0) < 0.05) {
            EXPECT_NEAR(c.width_px, 40.0, 1.5);
        }
    }
}

TEST(FindCandidates, FindsTheAxesOfARotatedBox) {
    for (double yaw : {0.3, 0.6, M_PI / 4}) {
        const Scene s = one_box(yaw);
        const auto cands = find_candidates(s.depth_view(), s.rgb_view(), std::nullopt, Config{});
        // The box's axes are at yaw and yaw + pi/2 in the image (v down); the report's angle of a
        // closing direction (cos yaw, sin yaw) is grasp_angle of it.
        EXPECT_GT(count_near_axis(cands, grasp_angle(std::cos(yaw), std::sin(yaw))), 10) << yaw;
        EXPECT_GT(count_near_axis(cands, grasp_angle(-std::sin(yaw), std::cos(yaw))), 10) << yaw;
    }
}

TEST(FindCandidates, NoPairAcrossTheTableBetweenTwoBoxes) {
    Scene s;
    s.cols = 200;
    s.boxes = {Box{50.0, 60.0, 30.0, 30.0}, Box{140.0, 60.0, 30.0, 30.0}};
    s.render();
    Config config;
    config.object_test = ObjectTest::foreground;  // no colour help: the physics must reject it
    const auto cands = find_candidates(s.depth_view(), s.rgb_view(), std::nullopt, config);
    ASSERT_FALSE(cands.empty());
    for (const Candidate& c : cands) {
        const bool on_a = Scene::inside(s.boxes[0], c.center.x(), c.center.y());
        const bool on_b = Scene::inside(s.boxes[1], c.center.x(), c.center.y());
        EXPECT_TRUE(on_a || on_b) << "centre " << c.center.transpose();
        EXPECT_LE(c.width_px, 31.0) << "only across a box's sides, never across the gap or a diagonal";
    }
}

TEST(FindCandidates, ColourTestAskedForByNameRejectsAGreyBox) {
    Scene s;
    s.boxes.push_back(Box{80.0, 60.0, 40.0, 40.0, 0.0, 0.05, 128, 128, 128});
    s.render();
    Config color;
    color.object_test = ObjectTest::color;
    EXPECT_TRUE(find_candidates(s.depth_view(), s.rgb_view(), std::nullopt, color).empty());
    EXPECT_FALSE(find_candidates(s.depth_view(), s.rgb_view(), std::nullopt, Config{}).empty());
}

TEST(FindCandidates, AnRgbImageNeverBlindsTheDefaultTestToObjectsOfOtherColours) {
    for (const auto& [r, g, b] : {std::tuple{30, 60, 200}, std::tuple{128, 128, 128}, std::tuple{20, 20, 20}}) {
        Scene s;
        s.boxes.push_back(Box{80.0, 60.0, 40.0, 40.0, 0.0, 0.05, static_cast<std::uint8_t>(r),
                              static_cast<std::uint8_t>(g), static_cast<std::uint8_t>(b)});
        s.render();
        expect_both_axes_of_an_upright_box(find_candidates(s.depth_view(), s.rgb_view(), std::nullopt, Config{}));
    }
}

TEST(FindCandidates, WithoutRgbTheForegroundTestFindsTheBox) {
    const Scene s = one_box();
    const auto cands = find_candidates(s.depth_view(), RgbView{}, std::nullopt, Config{});
    expect_both_axes_of_an_upright_box(cands);
}

TEST(FindCandidates, WorksOnATiltedTable) {
    Scene s;
    s.tilt_du = 0.0006;
    s.tilt_dv = 0.0004;
    s.boxes.push_back(Box{80.0, 60.0, 40.0, 40.0});
    s.render();
    const auto cands = find_candidates(s.depth_view(), RgbView{}, std::nullopt, Config{});
    expect_both_axes_of_an_upright_box(cands);
}

TEST(FindCandidates, BoxWiderThanTheGripperGivesNoGrasp) {
    Scene s;
    s.cols = 240;
    s.boxes.push_back(Box{120.0, 60.0, 100.0, 100.0});
    s.render();
    EXPECT_TRUE(find_candidates(s.depth_view(), s.rgb_view(), std::nullopt, Config{}).empty());
    // With a camera the opening comes from the depth: 0.10 m at 0.55 m with fx = 1000 is 182 px.
    EXPECT_FALSE(find_candidates(s.depth_view(), s.rgb_view(), test::camera_for(s, 1000.0), Config{}).empty());
}

// The table ends at column 130 against a far background (3 m): a depth step whose near side is
// the table itself. Its edge pixels give no grasp and are dropped before any walk, each counted
// as off any object; the box keeps both its axes.
TEST(FindCandidates, AStepWhoseNearSideIsTheTableIsOffAnyObjectBeforeTheWalk) {
    Scene s = one_box();
    for (int v = 0; v < s.rows; ++v) {
        for (int u = 130; u < s.cols; ++u) s.depth[static_cast<std::size_t>(v * s.cols + u)] = 3.0f;
    }
    Workspace workspace;
    Explanation why;
    const auto cands = find_candidates(s.depth_view(), RgbView{}, std::nullopt, Config{}, workspace, &why);
    expect_both_axes_of_an_upright_box(cands);
    for (const Candidate& c : cands) EXPECT_TRUE(Scene::inside(s.boxes[0], c.center.x(), c.center.y()));
    EXPECT_GE(why.search.off_object, s.rows - 2);  // the table's last column, on every interior row
    EXPECT_EQ(why.search.too_wide + why.search.not_flat + why.search.border, 0);
}

// A wall 380 pixels long and 12 wide (a bin's side) is as graspable across as a block, but it is
// a fixture: no candidate on it, each counted as such. A 40-pixel box beside it keeps its own.
TEST(FindCandidates, NoCandidateOnARegionLargerThanAnObjectCanBe) {
    Scene s;
    s.rows = 160;
    s.cols = 420;
    s.boxes.push_back(Box{210.0, 30.0, 380.0, 12.0});
    s.boxes.push_back(Box{210.0, 110.0, 40.0, 40.0});
    s.render();
    Workspace workspace;
    Explanation why;
    const auto cands = find_candidates(s.depth_view(), RgbView{}, std::nullopt, Config{}, workspace, &why);
    EXPECT_GT(why.search.fixture, 100);
    ASSERT_FALSE(cands.empty());
    for (const Candidate& c : cands) EXPECT_TRUE(Scene::inside(s.boxes[1], c.center.x(), c.center.y()));
    // A larger limit takes the wall for an object again.
    Config lenient;
    lenient.max_object_size_px = 500.0;
    Explanation lenient_why;
    const auto with_wall = find_candidates(s.depth_view(), RgbView{}, std::nullopt, lenient, workspace, &lenient_why);
    EXPECT_EQ(lenient_why.search.fixture, 0);
    EXPECT_TRUE(std::any_of(with_wall.begin(), with_wall.end(),
                            [&](const Candidate& c) { return Scene::inside(s.boxes[0], c.center.x(), c.center.y()); }));
}

TEST(FindCandidates, ASlitWithNoReadingThroughTheBoxIsFilledAndGraspedAcross) {
    Scene s = one_box();
    for (int v = 0; v < s.rows; ++v) s.at(80, v) = std::numeric_limits<float>::quiet_NaN();  // a dropout slit
    expect_both_axes_of_an_upright_box(find_candidates(s.depth_view(), s.rgb_view(), std::nullopt, Config{}));
}

TEST(FindCandidates, NoSpanCrossesAHoleThatReachesTheImageBorder) {
    Scene s = one_box();
    // Columns 80.. have no reading in any row: each run of holes reaches the border, so none is filled.
    for (int v = 0; v < s.rows; ++v) {
        for (int u = 80; u < s.cols; ++u) s.at(u, v) = std::numeric_limits<float>::quiet_NaN();
    }
    for (const Candidate& c : find_candidates(s.depth_view(), s.rgb_view(), std::nullopt, Config{})) {
        EXPECT_LT(std::max(c.p1.x(), c.p2.x()), 80) << c.p1.transpose() << " -> " << c.p2.transpose();
    }
}

TEST(FindCandidates, AllInvalidDepthGivesNoCandidates) {
    for (float bad : {0.0f, std::numeric_limits<float>::quiet_NaN()}) {
        std::vector<float> d(50 * 40, bad);
        EXPECT_TRUE(find_candidates(view_of(d, 40, 50), RgbView{}, std::nullopt, Config{}).empty());
    }
}

TEST(FindCandidates, ANarrowFrictionConeKeepsOnlyPairsAlongTheBoxAxes) {
    // At the corners the central-difference normals tilt by up to 45 degrees: a near-zero cone
    // keeps only the pairs whose contact normals lie on the closing line.
    Scene s = one_box();
    Config strict;
    strict.friction_coef = 0.01;
    strict.antipodal_tolerance = 0.01;
    const auto loose = find_candidates(s.depth_view(), s.rgb_view(), std::nullopt, Config{});
    const auto tight = find_candidates(s.depth_view(), s.rgb_view(), std::nullopt, strict);
    EXPECT_LE(tight.size(), loose.size());
    for (const Candidate& c : tight) {
        EXPECT_TRUE(angle_mod_pi_distance(c.angle, 0.0) < 0.02 || angle_mod_pi_distance(c.angle, M_PI / 2) < 0.02);
    }
}

TEST(FindCandidates, TinyDepthsWithACameraStayInsideTheImage) {
    // 1e-30 m makes the maximum opening 1e30 pixels: lengths are capped at the image's diagonal.
    Scene s = one_box();
    for (float& z : s.depth) z *= 1e-30f;
    for (const Candidate& c : find_candidates(s.depth_view(), s.rgb_view(), test::camera_for(s), Config{})) {
        EXPECT_LE(c.width_px, std::hypot(s.rows, s.cols));
    }
}

TEST(SearchPairs, ReadsEdgesInAnyOrderAndRejectsIndicesOutsideTheImage) {
    const Scene s = one_box();
    const DepthView depth = s.depth_view();  // ObjectRegions keeps references to the views
    const RgbView rgb = s.rgb_view();
    const Config config;
    std::vector<int> edges;
    find_edges(depth, static_cast<float>(config.edge_threshold), edges);
    const SupportPlane support = support_plane_for(depth, rgb, std::nullopt, config);
    const auto search = [&](const std::vector<int>& from) {
        GradientTiles gradient;
        gradient.reset(depth);
        ObjectRegions objects;
        objects.reset(depth, rgb, config, support);
        return search_pairs(depth, from, gradient, objects, std::nullopt, config, support);
    };
    const auto by_contacts = [](std::vector<Candidate> c) {
        std::sort(c.begin(), c.end(), [](const Candidate& a, const Candidate& b) {
            return std::make_tuple(a.p1.y(), a.p1.x(), a.p2.y(), a.p2.x()) <
                   std::make_tuple(b.p1.y(), b.p1.x(), b.p2.y(), b.p2.x());
        });
        return c;
    };
    const auto in_order = by_contacts(search(edges));
    ASSERT_GT(in_order.size(), 20u);
    std::vector<int> reversed(edges.rbegin(), edges.rend());
    const auto out_of_order = by_contacts(search(reversed));
    ASSERT_EQ(out_of_order.size(), in_order.size());
    for (std::size_t i = 0; i < in_order.size(); ++i) {
        EXPECT_EQ(out_of_order[i].p1, in_order[i].p1) << i;
        EXPECT_EQ(out_of_order[i].p2, in_order[i].p2) << i;
    }
    for (const int bad : {-1, s.rows * s.cols}) {
        std::vector<int> with_bad = edges;
        with_bad.push_back(bad);
        EXPECT_THROW(search(with_bad), std::invalid_argument) << bad;
    }
}
