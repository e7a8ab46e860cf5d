#include "graspfind/pipeline.hpp"

#include "graspfind/clearance.hpp"

#include "graspfind/score.hpp"
#include "graspfind/search.hpp"
#include "graspfind/select.hpp"
#include "scenes.hpp"

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>
#include <vector>

using namespace graspfind;
using graspfind::test::Box;
using graspfind::test::Scene;

namespace {

// Expects `f` to throw std::invalid_argument whose message contains `needle`.
template <typename F>
void expect_invalid(F&& f, const std::string& needle) {
    try {
        f();
        FAIL() << "no exception; expected one naming " << needle;
    } catch (const std::invalid_argument& e) {
        EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
}

Scene three_boxes() {
    Scene s;
    s.rows = 160;
    s.cols = 260;
    s.boxes = {Box{50, 60, 36, 36, 0.0, 0.05, 255, 128, 0}, Box{130, 100, 36, 36, 0.4, 0.05, 230, 13, 13},
               Box{210, 60, 36, 36, 1.0, 0.05, 255, 230, 0}};
    s.render();
    return s;
}

double angle_mod_pi_distance(double a, double b) {
    const double d = std::fmod(std::abs(a - b), M_PI);
    return std::min(d, M_PI - d);
}

// Whether g grasps box b across one of its axes, near its centre, at about its size.
bool grasps_box(const Grasp& g, const Box& b) {
    const double axis_1 = grasp_angle(std::cos(b.yaw), std::sin(b.yaw));
    const double axis_2 = grasp_angle(-std::sin(b.yaw), std::cos(b.yaw));
    const bool on_axis =
        std::min(angle_mod_pi_distance(g.angle, axis_1), angle_mod_pi_distance(g.angle, axis_2)) < 10.0 * M_PI / 180.0;
    const double off = (g.center - Eigen::Vector2d(b.u, b.v)).norm();
    return on_axis && off < 0.2 * b.size_u && std::abs(g.width_px - b.size_u) < 0.15 * b.size_u;
}

}  // namespace

TEST(FindGrasp, TwoGoodGraspsOnEveryBox) {
    const Scene s = three_boxes();
    for (const auto& camera : {std::optional<Camera>{}, std::optional<Camera>{test::camera_for(s)}}) {
        const auto grasps = find_grasp(s.depth_view(), s.rgb_view(), camera, Config{}, 6);
        ASSERT_EQ(grasps.size(), 6u);
        for (std::size_t b = 0; b < s.boxes.size(); ++b) {
            int good = 0;
            for (const Grasp& g : grasps) good += grasps_box(g, s.boxes[b]) ? 1 : 0;
            EXPECT_GE(good, 2) << "box " << b << (camera ? " with" : " without") << " a camera";
        }
    }
}

TEST(FindGrasp, PoseHasTheApproachIntoTheTableAndTheClosingDirectionAsX) {
    const Scene s = three_boxes();
    const Camera camera = test::camera_for(s);
    for (const Grasp& g : find_grasp(s.depth_view(), s.rgb_view(), camera, Config{}, 6)) {
        ASSERT_TRUE(g.pose && g.width_m);
        const Eigen::Matrix4d& T = *g.pose;
        const Eigen::Matrix3d R = T.block<3, 3>(0, 0);
        EXPECT_NEAR((R.transpose() * R - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-9);
        EXPECT_NEAR(R.determinant(), 1.0, 1e-9);
        EXPECT_GT(T(2, 2), 0.99) << "top faces face the camera: approach along +z";
        const Eigen::Vector3d closing = T.block<3, 1>(0, 0);
        const Eigen::Vector2d seen(closing.x(), closing.y());
        const Eigen::Vector2d expected(std::sin(g.angle), -std::cos(g.angle));
        EXPECT_NEAR(std::abs(seen.normalized().dot(expected)), 1.0, 1e-3);
        EXPECT_NEAR(T(2, 3), 0.55, 1e-6) << "origin on the top face";
        EXPECT_NEAR(*g.width_m, g.width_px * 0.55 / camera.fx, 1e-6);
    }
}

TEST(FindGrasp, GraspsWhoseFingersFitComeFirstEachPartByScore) {
    // Three boxes, and a post 8 mm beside the first box's +u side, 2 cm taller: the fingers of
    // grasps closing along u on that box land on it.
    Scene s = three_boxes();
    const Box& b = s.boxes[0];
    s.boxes.push_back(Box{b.u + b.size_u / 2 + 7 + 4, b.v, 8, 40, 0.0, 0.07});
    s.render();
    const Config config;
    const Camera camera = test::camera_for(s);
    // Places enough for every grasp apart, the alternates beside them and some that do not fit.
    const auto grasps = find_grasp(s.depth_view(), s.rgb_view(), camera, config, 200);
    const auto candidates = find_candidates(s.depth_view(), s.rgb_view(), camera, config);
    const Similarity similarity = similarity_for(candidates, camera, config);
    // The three parts, in this order: the grasps apart that fit (0), the alternates (1: similar to
    // one listed before), those that do not fit (2); each by score.
    const auto part_of = [&](std::size_t i) {
        if (!grasps[i].clearance_passed) return 2;
        const auto near = [&](const Grasp& g) { return similar(grasps[i], g, similarity); };
        return std::any_of(grasps.begin(), grasps.begin() + static_cast<long>(i), near) ? 1 : 0;
    };
    std::map<int, int> in_part;
    for (std::size_t i = 0; i < grasps.size(); ++i) {
        ++in_part[part_of(i)];
        if (i + 1 == grasps.size()) break;
        EXPECT_LE(part_of(i), part_of(i + 1)) << "grasp " << i;
        if (part_of(i) == part_of(i + 1)) {
            EXPECT_GE(grasps[i].score, grasps[i + 1].score) << "grasp " << i;
        }
    }
    EXPECT_GE(in_part[0], 6);
    EXPECT_GT(in_part[1], 0);
    EXPECT_GT(in_part[2], 0);  // some fail: the post is in their way
    // Those that fail take no place from one that fits: of four places, select_best's, by score
    // alone and tested after, hold fewer that fit than find_grasp's, which hold every one of them.
    const auto four = find_grasp(s.depth_view(), s.rgb_view(), camera, config, 4);
    const auto passing = static_cast<std::size_t>(
        std::count_if(four.begin(), four.end(), [](const Grasp& g) { return g.clearance_passed; }));
    auto selected =
        select_best(candidates, score_candidates(candidates, similarity), similarity, config.grasps_per_object, 4);
    std::size_t selected_passing = 0;
    for (Grasp& o : selected) {
        check_clearance(o, s.depth_view(), camera, config);
        if (!o.clearance_passed) continue;
        ++selected_passing;
        const auto same = [&](const Grasp& g) { return o.p1 == g.p1 && o.p2 == g.p2; };
        EXPECT_EQ(std::count_if(four.begin(), four.begin() + static_cast<long>(passing), same), 1);
    }
    EXPECT_LT(selected_passing, selected.size());
    EXPECT_GT(passing, selected_passing);
}

TEST(FindGrasp, AllZeroOrAllNanDepthGivesNoGraspsNotAnError) {
    for (float bad : {0.0f, std::numeric_limits<float>::quiet_NaN()}) {
        std::vector<float> d(30 * 20, bad);
        EXPECT_TRUE(find_grasp(view_of(d, 20, 30), RgbView{}, std::nullopt, Config{}, 6).empty());
    }
}

TEST(FindGrasp, OnePixelAndOneRowImagesGiveNoGrasps) {
    for (auto [rows, cols] : {std::pair{1, 1}, std::pair{1, 50}, std::pair{50, 1}}) {
        std::vector<float> d(static_cast<std::size_t>(rows * cols), 0.5f);
        EXPECT_TRUE(find_grasp(view_of(d, rows, cols), RgbView{}, std::nullopt, Config{}, 6).empty());
    }
}

TEST(FindGrasp, RejectsEmptyDepthNamingTheArgument) {
    std::vector<float> d;
    expect_invalid([&] { find_grasp(view_of(d, 0, 0), RgbView{}, std::nullopt, Config{}, 6); }, "depth");
}

TEST(FindGrasp, RejectsRgbOfAnotherSizeNamingBothShapes) {
    std::vector<float> d(20 * 10, 0.5f);
    std::vector<std::uint8_t> rgb(20 * 11 * 3, 0);
    expect_invalid([&] { find_grasp(view_of(d, 10, 20), view_of(rgb, 11, 20), std::nullopt, Config{}, 6); },
                   "rgb: shape (11, 20) does not match depth (10, 20)");
}

TEST(FindGrasp, RejectsACameraWithANonPositiveFocalLength) {
    std::vector<float> d(20 * 10, 0.5f);
    for (double fx : {0.0, -1.0, std::nan("")}) {
        expect_invalid(
            [&] {
                find_grasp(view_of(d, 10, 20), RgbView{}, Camera{fx, 1, 0, 0}, Config{}, 6);
            },
            "camera: fx");
    }
    expect_invalid([&] { find_grasp(view_of(d, 10, 20), RgbView{}, Camera{1, 0, 0, 0}, Config{}, 6); }, "camera: fy");
}

TEST(FindGrasp, RejectsANonPositiveNBest) {
    std::vector<float> d(20 * 10, 0.5f);
    for (int n : {0, -3}) {
        expect_invalid([&] { find_grasp(view_of(d, 10, 20), RgbView{}, std::nullopt, Config{}, n); }, "n_best");
    }
}

TEST(FindGrasp, NamesABadInputBeforeABadNBest) {
    std::vector<float> d(20 * 10, 0.5f);
    std::vector<std::uint8_t> rgb(20 * 11 * 3, 0);
    expect_invalid([&] { find_grasp(view_of(d, 10, 20), view_of(rgb, 11, 20), std::nullopt, Config{}, 0); },
                   "rgb: shape (11, 20) does not match depth (10, 20)");
    // With no grasp to select on all-invalid depth, n_best is still checked.
    std::vector<float> holes(20 * 10, 0.0f);
    expect_invalid([&] { find_grasp(view_of(holes, 10, 20), RgbView{}, std::nullopt, Config{}, 0); }, "n_best");
}

TEST(FindGrasp, RejectsThresholdsOutOfRangeNamingTheField) {
    std::vector<float> d(20 * 10, 0.5f);
    auto run = [&](const Config& c) { find_grasp(view_of(d, 10, 20), RgbView{}, std::nullopt, c, 6); };
    Config c;
    c.edge_threshold = -0.1;
    expect_invalid([&] { run(c); }, "edge_threshold");
    c = Config{};
    c.antipodal_tolerance = 4.0;
    expect_invalid([&] { run(c); }, "antipodal_tolerance");
    c = Config{};
    c.friction_coef = 0.0;
    expect_invalid([&] { run(c); }, "friction_coef");
    c = Config{};
    c.max_opening_m = std::numeric_limits<double>::infinity();
    expect_invalid([&] { run(c); }, "max_opening_m");
    c = Config{};
    c.min_saturation = 1.5;
    expect_invalid([&] { run(c); }, "min_saturation");
    c = Config{};
    c.object_test = ObjectTest::color;
    expect_invalid([&] { run(c); }, "rgb");
}

TEST(GraspsToArray, OneRowPerGraspWithTheNamedColumns) {
    const Scene s = three_boxes();
    const auto grasps = find_grasp(s.depth_view(), s.rgb_view(), std::nullopt, Config{}, 4);
    const Eigen::MatrixXd a = grasps_to_array(grasps);
    ASSERT_EQ(a.rows(), 4);
    ASSERT_EQ(a.cols(), static_cast<Eigen::Index>(grasp_array_columns().size()));
    EXPECT_DOUBLE_EQ(a(0, 0), grasps[0].center.x());
    EXPECT_DOUBLE_EQ(a(0, 2), grasps[0].angle);
    EXPECT_TRUE(std::isnan(a(0, 8))) << "no width_m without a camera";
    EXPECT_DOUBLE_EQ(a(0, 13), 0.0);
}
