// Depth conditioning for real sensors (conditioning.hpp) and the pipeline's use of it: holes
// filled from the far side, the noise estimated from the data, flat regions smoothed away from
// edges, thresholds derived from the noise, and the explanation of a frame's result.
#include "graspfind/conditioning.hpp"

#include "graspfind/pipeline.hpp"

#include "scenes.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <random>

using namespace graspfind;
using graspfind::test::Box;
using graspfind::test::Scene;

namespace {

constexpr float kNoReading = 0.0f;

Scene one_box() {
    Scene s;
    s.boxes.push_back(Box{80.0, 60.0, 40.0, 40.0, 0.0});
    s.render();
    return s;
}

// What a triangulating sensor does to the scene: axial noise sigma_1m * z^2, 1 mm quantisation,
// and the shadow of every step: `shadow_px` pixels with no reading on the far side of each rise.
Scene as_a_sensor_sees_it(Scene s, double sigma_1m, int shadow_px, unsigned seed = 7) {
    std::mt19937 rng(seed);
    std::normal_distribution<double> unit(0.0, 1.0);
    const std::vector<float> clean = s.depth;
    for (int v = 0; v < s.rows; ++v) {
        for (int u = 0; u < s.cols; ++u) {
            const double z = clean[static_cast<std::size_t>(v * s.cols + u)];
            s.at(u, v) = static_cast<float>(std::round((z + sigma_1m * z * z * unit(rng)) * 1000.0) / 1000.0);
        }
    }
    for (int v = 0; v < s.rows; ++v) {
        for (int u = 1; u < s.cols; ++u) {
            const std::size_t i = static_cast<std::size_t>(v * s.cols + u);
            if (clean[i] - clean[i - 1] > 0.02f) {  // the box's right edge: the table behind it
                for (int k = 0; k < shadow_px && u + k < s.cols; ++k) s.at(u + k, v) = kNoReading;
            }
        }
    }
    return s;
}

}  // namespace

TEST(FillHoles, AShadowBesideAStepTakesTheFarSidesDepthSoTheNearFaceEndsInAStep) {
    Scene s = one_box();  // the box's top is columns 60..100 at 0.55 m, the table 0.6 m
    for (int v = 0; v < s.rows; ++v) {
        for (int u = 101; u < 105; ++u) s.at(u, v) = std::numeric_limits<float>::quiet_NaN();
    }
    std::vector<float> out;
    HoleScratch scratch;
    const FilledHoles holes = fill_holes(s.depth_view(), out, scratch);
    EXPECT_EQ(holes.holes, 4 * s.rows);
    EXPECT_EQ(holes.filled, 4 * s.rows);
    const auto at = [&](int u, int v) { return out[static_cast<std::size_t>(v * s.cols + u)]; };
    EXPECT_FLOAT_EQ(at(100, 60), 0.55f);  // the near face's last reading stays
    for (int u = 101; u < 105; ++u) EXPECT_FLOAT_EQ(at(u, 60), 0.6f) << u;
}

TEST(FillHoles, TakesTheShorterRunAndLeavesHolesThatReachTheBorder) {
    std::vector<float> d(10 * 12, 1.0f);
    const auto at = [&](int u, int v) -> float& { return d[static_cast<std::size_t>(v * 12 + u)]; };
    for (int v = 2; v < 8; ++v) at(5, v) = kNoReading;   // a vertical strip: its rows' runs are 1 long
    at(4, 4) = 0.9f;                                     // nearer on the left of one row
    at(6, 5) = 1.2f;                                     // farther on the right of another
    for (int u = 0; u < 12; ++u) at(u, 9) = kNoReading;  // the last row: every run reaches the border
    std::vector<float> out;
    HoleScratch scratch;
    const FilledHoles holes = fill_holes(view_of(d, 10, 12), out, scratch);
    EXPECT_EQ(holes.holes, 6 + 12);  // the strip and the last row
    EXPECT_EQ(holes.filled, 6);
    const auto filled = [&](int u, int v) { return out[static_cast<std::size_t>(v * 12 + u)]; };
    EXPECT_FLOAT_EQ(filled(5, 4), 1.0f);  // max(0.9, 1.0), along the row
    EXPECT_FLOAT_EQ(filled(5, 5), 1.2f);  // max(1.0, 1.2)
    EXPECT_FLOAT_EQ(filled(5, 3), 1.0f);
    for (int u = 0; u < 12; ++u) EXPECT_EQ(filled(u, 9), kNoReading) << u;
}

TEST(FillHoles, AFrameWithoutHolesIsCopiedExactly) {
    const Scene s = one_box();
    std::vector<float> out;
    HoleScratch scratch;
    const FilledHoles holes = fill_holes(s.depth_view(), out, scratch);
    EXPECT_EQ(holes.holes, 0);
    EXPECT_EQ(holes.filled, 0);
    EXPECT_EQ(out, s.depth);
}

TEST(EstimateNoise, RecoversSigmaGrowingWithDepthSquaredOnATiltedTable) {
    for (const double sigma_1m : {0.002, 0.005, 0.01}) {
        // A tilted table, a plane in 3-D, so 1 / z is affine in the pixel: 0.6 m to about 0.92 m across.
        Scene s;
        s.rows = 240;
        s.cols = 320;
        s.render();
        std::mt19937 rng(3);
        std::normal_distribution<double> unit(0.0, 1.0);
        for (int v = 0; v < s.rows; ++v) {
            for (int u = 0; u < s.cols; ++u) {
                const double z = 1.0 / (1.0 / 0.6 - 0.0018 * u);
                s.at(u, v) = static_cast<float>(z + sigma_1m * z * z * unit(rng));
            }
        }
        const NoiseEstimate noise = estimate_noise(s.depth_view());
        EXPECT_EQ(noise.samples, 14 * 18);  // about 300 patches: every 16 px each way, mirror-symmetric
        EXPECT_NEAR(noise.sigma_1m, sigma_1m, 0.1 * sigma_1m);
        EXPECT_NEAR(noise.reference_m, 1.0 / (1.0 / 0.6 - 0.0018 * 160), 0.01);  // the middle column
    }
}

TEST(EstimateNoise, IgnoresThePatchesOnEdgesWhileTheyAreFewerThanHalf) {
    Scene s;
    s.rows = 240;
    s.cols = 320;
    for (int k = 0; k < 6; ++k) s.boxes.push_back(Box{40.0 + 50 * k, 120.0, 30.0, 150.0, 0.3 * k, 0.02 + 0.01 * k});
    s.render();
    std::mt19937 rng(5);
    std::normal_distribution<double> unit(0.0, 1.0);
    for (float& z : s.depth) z = static_cast<float>(z + 0.004 * z * z * unit(rng));
    EXPECT_NEAR(estimate_noise(s.depth_view()).sigma_1m, 0.004, 0.0006);
}

TEST(EstimateNoise, IsNoneOnAFrameWithoutEnoughReadingsAndTinyOnARenderedOne) {
    std::vector<float> holes(40 * 50, kNoReading);
    EXPECT_EQ(estimate_noise(view_of(holes, 40, 50)).samples, 0);
    EXPECT_EQ(estimate_noise(view_of(holes, 40, 50)).sigma_m(), 0.0);
    const Scene s = one_box();
    const NoiseEstimate clean = estimate_noise(s.depth_view());
    EXPECT_GE(clean.samples, 50);
    EXPECT_LT(clean.sigma_m(), 1e-6);
}

TEST(SmoothAwayFromEdges, TakesTheMeanOfTheWindowsReadingsAsOpenCvsBoxFiltersGiveIt) {
    // The reference: cv::boxFilter, unnormalised and the border replicated, of the readings over
    // that of a 0/1 plane of them; within the radius of an edge pixel, and on a hole, the depth.
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> depth(0.3f, 1.2f);
    std::bernoulli_distribution hole(0.1), edge(0.01);
    struct Case {
        int rows, cols, radius;
        int hole_row_period;  // holes only in every such row (0: none), so windows of rows without any
    };
    for (const Case& frame :
         {Case{37, 53, 3, 1}, Case{5, 4, 3, 1}, Case{64, 1, 2, 1}, Case{70, 41, 3, 30}, Case{20, 30, 3, 0}}) {
        const int rows = frame.rows, cols = frame.cols, radius = frame.radius;  // a lambda reads them
        cv::Mat1f z(rows, cols);
        for (int r = 0; r < rows; ++r) {
            const bool holes = frame.hole_row_period > 0 && r % frame.hole_row_period == 0;
            for (float& v : z.row(r)) v = holes && hole(rng) ? 0.0f : depth(rng);
        }
        std::vector<int> edges;
        for (int i = 0; i < rows * cols; ++i) {
            if (edge(rng)) edges.push_back(i);
        }
        cv::Mat1f sum, count, readings;
        cv::Mat1b(z > 0.0f).convertTo(readings, CV_32F, 1.0 / 255.0);
        const cv::Size side{2 * radius + 1, 2 * radius + 1};
        cv::boxFilter(z, sum, CV_32F, side, {-1, -1}, false, cv::BORDER_REPLICATE);
        cv::boxFilter(readings, count, CV_32F, side, {-1, -1}, false, cv::BORDER_REPLICATE);
        std::vector<float> smoothed(z.begin(), z.end());
        SmoothingScratch scratch;
        smooth_away_from_edges(smoothed, rows, cols, edges, radius, scratch);
        for (int r = 0; r < rows; ++r) {
            for (int c = 0; c < cols; ++c) {
                const bool near_edge = std::any_of(edges.begin(), edges.end(), [&](int e) {
                    return std::abs(e / cols - r) <= radius && std::abs(e % cols - c) <= radius;
                });
                const float expected = (near_edge || z(r, c) == 0.0f) ? z(r, c) : sum(r, c) / count(r, c);
                // Within the rounding of the readings to kWindowSumUnitM and of the float sums.
                EXPECT_NEAR(smoothed[static_cast<std::size_t>(r * cols + c)], expected, kWindowSumUnitM / 2 + 1e-6)
                    << rows << "x" << cols << " at " << r << ", " << c;
            }
        }
    }
}

TEST(SmoothAwayFromEdges, ReadsANanAsAHoleAndKeepsIt) {
    // A NaN must not reach its neighbours' means (nor become an integer: undefined behaviour).
    const int rows = 20, cols = 24;
    std::vector<float> with_nan(static_cast<std::size_t>(rows * cols));
    std::mt19937 rng(9);
    std::uniform_real_distribution<float> depth(0.5f, 0.7f);
    for (float& v : with_nan) v = depth(rng);
    std::vector<float> with_hole = with_nan;
    const std::size_t at = 10 * cols + 12;
    with_nan[at] = std::numeric_limits<float>::quiet_NaN();
    with_hole[at] = 0.0f;
    SmoothingScratch scratch;
    smooth_away_from_edges(with_nan, rows, cols, {}, kSmoothingRadiusPx, scratch);
    smooth_away_from_edges(with_hole, rows, cols, {}, kSmoothingRadiusPx, scratch);
    EXPECT_TRUE(std::isnan(with_nan[at]));
    for (std::size_t i = 0; i < with_nan.size(); ++i) {
        if (i != at) {
            EXPECT_EQ(with_nan[i], with_hole[i]) << i;
        }
    }
}

TEST(SmoothAwayFromEdges, LowersTheNoiseOfFlatFacesAndKeepsTheStep) {
    const Scene clean = one_box();
    Scene s = clean;
    std::mt19937 rng(11);
    std::normal_distribution<double> noise(0.0, 0.003);
    for (float& z : s.depth) z = static_cast<float>(z + noise(rng));
    std::vector<int> edges;
    find_edges(s.depth_view(), 0.015f, edges);
    std::vector<float> smoothed = s.depth;
    SmoothingScratch scratch;
    smooth_away_from_edges(smoothed, s.rows, s.cols, edges, kSmoothingRadiusPx, scratch);
    double before = 0.0, after = 0.0;
    int n = 0;
    for (int v = 10; v < 110; ++v) {
        for (int u = 10; u < 50; ++u) {  // the table left of the box, away from its edge
            const std::size_t i = static_cast<std::size_t>(v * s.cols + u);
            before += std::pow(s.depth[i] - clean.depth[i], 2);
            after += std::pow(smoothed[i] - clean.depth[i], 2);
            ++n;
        }
    }
    EXPECT_LT(std::sqrt(after / n), std::sqrt(before / n) / 4.0);
    for (const int e : edges) EXPECT_EQ(smoothed[static_cast<std::size_t>(e)], s.depth[static_cast<std::size_t>(e)]);
}

TEST(AdaptedToNoise, NeverLowersTheConfiguredThresholdsAndRaisesThemWithTheNoise) {
    const Config config;
    const Config clean = adapted_to_noise(config, 0.0);
    EXPECT_EQ(clean.edge_threshold, config.edge_threshold);
    EXPECT_EQ(clean.flatness_tolerance_m, config.flatness_tolerance_m);
    EXPECT_EQ(clean.foreground_min_height_m, config.foreground_min_height_m);
    const Config noisy = adapted_to_noise(config, 0.003);
    EXPECT_DOUBLE_EQ(noisy.flatness_tolerance_m, 0.012);
    EXPECT_DOUBLE_EQ(noisy.foreground_min_height_m, 0.012);
    EXPECT_DOUBLE_EQ(noisy.edge_threshold, 0.009);                                     // 3 sigma = 9 mm is over 7.5 mm
    EXPECT_EQ(adapted_to_noise(config, 0.002).edge_threshold, config.edge_threshold);  // 6 mm is under it
    EXPECT_DOUBLE_EQ(adapted_to_noise(config, 0.01).edge_threshold, 0.03);
}

TEST(ConditionFrame, ReadsACleanFrameAsItIsWithoutACopy) {
    const Scene s = one_box();
    Workspace workspace;
    const ConditionedFrame frame = condition_frame(s.depth_view(), Config{}, workspace);
    EXPECT_EQ(frame.depth.data, s.depth_view().data);
    EXPECT_EQ(frame.filled_pixels, 0);
    EXPECT_FALSE(frame.smoothed);
    EXPECT_TRUE(frame.support.found);
}

// A box whose left edge a sensor blended over three pixels, unevenly (a fifth, three fifths and
// nine tenths of the way down), so that the middle pixel's gradient is the largest across it, with
// noise of `sigma_m` at the box's depth (none: a renderer's blended step).
Scene box_with_a_blended_left_edge(double sigma_m) {
    Scene s = one_box();  // the top is columns 60..100 at 0.55 m, the table 0.6 m
    std::mt19937 rng(3);
    std::normal_distribution<double> unit(0.0, 1.0);
    constexpr std::array<double, 3> kBlend = {0.2, 0.6, 0.9};  // of the way from the table to the top
    for (int v = 0; v < s.rows; ++v) {
        if (s.at(70, v) < 0.575f) {  // a row across the box
            for (std::size_t k = 0; k < kBlend.size(); ++k) {
                s.at(57 + static_cast<int>(k), v) = static_cast<float>(0.6 - 0.05 * kBlend[k]);
            }
        }
        for (int u = 0; u < s.cols; ++u) s.at(u, v) = static_cast<float>(s.at(u, v) + sigma_m * unit(rng));
    }
    return s;
}

// The edge pixels of row v in columns [50, 64]: the box's left edge.
int left_edge_pixels(const std::vector<int>& edges, const Scene& s, int v) {
    return static_cast<int>(std::count_if(
        edges.begin(), edges.end(), [&](int e) { return e / s.cols == v && e % s.cols >= 50 && e % s.cols <= 64; }));
}

TEST(FindFrameEdges, ASensorsBlendedStepIsOneRidgeWideAtAnyNoiseARenderersKeepsItsBand) {
    // 0.2 mm: a sensor's, under the noise that is smoothed (kSmoothAboveSigmaM).
    for (const double sigma_m : {0.0, 0.0002}) {
        const Scene s = box_with_a_blended_left_edge(sigma_m);
        Workspace workspace;
        const ConditionedFrame frame = condition_frame(s.depth_view(), Config{}, workspace);
        EXPECT_FALSE(frame.smoothed);
        EXPECT_EQ(from_a_sensor(frame.noise), sigma_m > 0.0);
        std::vector<int> edges;
        find_frame_edges(frame, edges);
        for (int v = 45; v <= 75; ++v) {  // the box's rows, away from its corners
            EXPECT_EQ(left_edge_pixels(edges, s, v), sigma_m > 0.0 ? 1 : 3) << "row " << v << ", noise " << sigma_m;
        }
    }
}

TEST(FindFrameEdges, OnASmoothedFrameAreTheStepsKeptSharpWithoutASecondPassOverTheFrame) {
    const Scene s = as_a_sensor_sees_it(one_box(), 0.006, 4);  // 2.2 mm at 0.6 m
    Workspace workspace;
    const ConditionedFrame frame = condition_frame(s.depth_view(), Config{}, workspace);
    ASSERT_TRUE(frame.smoothed);
    std::vector<int> edges = workspace.edges;  // the steps the smoothing kept sharp
    find_frame_edges(frame, edges);
    // What a second full pass over the smoothed frame finds: a superset, larger by a few at most.
    std::vector<int> full;
    find_steps(frame.depth, static_cast<float>(frame.config.edge_threshold), frame.noise.sigma_1m, full);
    keep_ridges(frame.depth, full, frame.config.flatness_tolerance_m);
    ASSERT_GT(full.size(), 100u);
    EXPECT_TRUE(std::includes(full.begin(), full.end(), edges.begin(), edges.end()));
    EXPECT_GE(edges.size(), full.size() * 97 / 100);
}

// The box as a stereo camera blends its sides: each pixel whose 3 x 3 window spans a step takes
// the window's mean (a band two pixels wide, between the top and the table), and noise of
// `sigma_m` everywhere.
Scene blended_by_a_sensor(const Scene& clean, double sigma_m) {
    Scene s = clean;
    std::mt19937 rng(5);
    std::normal_distribution<double> unit(0.0, 1.0);
    for (int v = 1; v + 1 < s.rows; ++v) {
        for (int u = 1; u + 1 < s.cols; ++u) {
            double sum = 0.0, lo = 1e9, hi = 0.0;
            for (int dv = -1; dv <= 1; ++dv) {
                for (int du = -1; du <= 1; ++du) {
                    const double z = clean.depth[static_cast<std::size_t>((v + dv) * s.cols + u + du)];
                    sum += z;
                    lo = std::min(lo, z);
                    hi = std::max(hi, z);
                }
            }
            if (hi - lo > 0.02) s.at(u, v) = static_cast<float>(sum / 9.0);
        }
    }
    for (float& z : s.depth) z = static_cast<float>(z + sigma_m * unit(rng));
    return s;
}

TEST(FindCandidates, ABoxsBlendedSideIsNoCurvedContourAndItsContactsLieOnTheTop) {
    // Read at the blended pixel, the chord to the top runs along the view, as at a lying
    // cylinder's contour; read where the surface starts, past the band, it is the flat top's.
    const Scene clean = one_box();  // the top 0.55 m, the table 0.6 m
    const Scene s = blended_by_a_sensor(clean, 0.0002);
    Workspace workspace;
    Explanation why;
    const auto cands = find_candidates(s.depth_view(), RgbView{}, test::camera_for(s), Config{}, workspace, &why);
    SCOPED_TRACE(why.summary());
    EXPECT_GT(why.noise.sigma_m(), kRenderedNoiseM);
    ASSERT_GE(cands.size(), 10u);
    for (const Candidate& c : cands) {
        for (const Eigen::Vector2i& p : {c.p1, c.p2}) {
            EXPECT_LT(s.depth[static_cast<std::size_t>(p.y() * s.cols + p.x())], 0.555f) << p.transpose();
        }
    }
}

TEST(FindCandidates, FindsBothAxesOfABoxSeenByANoisyQuantisedSensorWithShadows) {
    for (const double sigma_1m : {0.0, 0.003, 0.006, 0.01}) {  // up to 3.6 mm at 0.6 m
        const Scene s = as_a_sensor_sees_it(one_box(), sigma_1m, 4);
        Workspace workspace;
        Explanation why;
        const auto cands = find_candidates(s.depth_view(), RgbView{}, test::camera_for(s), Config{}, workspace, &why);
        SCOPED_TRACE(why.summary());
        EXPECT_GE(why.filled_pixels, 4 * 40);
        for (const Candidate& c : cands) {
            EXPECT_GT(s.depth[static_cast<std::size_t>(c.p1.y() * s.cols + c.p1.x())], 0.0f);
            EXPECT_GT(s.depth[static_cast<std::size_t>(c.p2.y() * s.cols + c.p2.x())], 0.0f);
        }
        // Within a quarter, and the 1 mm steps' own 0.29 mm where the noise is smaller.
        EXPECT_NEAR(why.noise.sigma_m(), sigma_1m * 0.36, 0.25 * sigma_1m * 0.36 + 0.0003);
        int across_u = 0, across_v = 0;
        for (const Candidate& c : cands) {
            EXPECT_TRUE(Scene::inside(s.boxes[0], c.center.x(), c.center.y()));
            across_u += std::abs(c.p2.x() - c.p1.x()) > 30 ? 1 : 0;
            across_v += std::abs(c.p2.y() - c.p1.y()) > 30 ? 1 : 0;
        }
        EXPECT_GT(across_u, 5) << sigma_1m;
        EXPECT_GT(across_v, 5) << sigma_1m;
    }
}

TEST(FindCandidates, FindsBothAxesOfABoxWhoseSidesASensorsFilterSpreadOverEightPixels) {
    // A 30 mm box whose top (0.57 m, 41 x 41 pixels) falls to the table over eight pixels on every
    // side, as the RealSense SDK's spatial filter leaves a block's sides: 3.75 mm a pixel, so no
    // central difference reaches the 7.5 mm threshold. Under 0.2 mm of noise: a sensor's frame.
    Scene s;
    s.render();
    std::mt19937 rng(11);
    std::normal_distribution<double> unit(0.0, 1.0);
    for (int v = 0; v < s.rows; ++v) {
        for (int u = 0; u < s.cols; ++u) {
            const int outside = std::max({std::abs(u - 80) - 20, std::abs(v - 60) - 20, 0});
            const double z = 0.6 - 0.03 * std::max(0.0, 1.0 - outside / 8.0);
            s.at(u, v) = static_cast<float>(z + 0.0002 * unit(rng));
        }
    }
    Workspace workspace;
    Explanation why;
    const auto cands = find_candidates(s.depth_view(), RgbView{}, test::camera_for(s), Config{}, workspace, &why);
    SCOPED_TRACE(why.summary());
    // Every centre on the box as it stood before the filter, its sides at the ramps' middles.
    int across_u = 0, across_v = 0;
    for (const Candidate& c : cands) {
        EXPECT_LE(std::abs(c.center.x() - 80.0), 24.0);
        EXPECT_LE(std::abs(c.center.y() - 60.0), 24.0);
        across_u += std::abs(c.p2.x() - c.p1.x()) > 30 ? 1 : 0;
        across_v += std::abs(c.p2.y() - c.p1.y()) > 30 ? 1 : 0;
    }
    EXPECT_GT(across_u, 5);
    EXPECT_GT(across_v, 5);
}

TEST(Explanation, SaysWhichStageEmptiedTheResult) {
    Workspace workspace;
    Explanation why;
    std::vector<float> holes(40 * 50, std::numeric_limits<float>::quiet_NaN());
    EXPECT_TRUE(find_grasp(view_of(holes, 40, 50), RgbView{}, std::nullopt, Config{}, 6, workspace, &why).empty());
    EXPECT_EQ(why.emptied_by(), "depth");
    EXPECT_EQ(why.valid_pixels, 0);

    std::vector<float> table(40 * 50, 0.6f);
    EXPECT_TRUE(find_grasp(view_of(table, 40, 50), RgbView{}, std::nullopt, Config{}, 6, workspace, &why).empty());
    EXPECT_EQ(why.emptied_by(), "edges");
    EXPECT_EQ(why.valid_pixels, 2000);
    for (int v = 10; v < 13; ++v) {
        for (int u = 20; u < 24; ++u) table[static_cast<std::size_t>(v * 50 + u)] = 0.0f;
    }
    find_grasp(view_of(table, 40, 50), RgbView{}, std::nullopt, Config{}, 6, workspace, &why);
    EXPECT_EQ(why.valid_pixels, 2000 - 12);
    EXPECT_EQ(why.filled_pixels, 12);

    Scene wide;  // wider than the 90 px opening: every walk is too wide
    wide.boxes.push_back(Box{80.0, 60.0, 120.0, 100.0});
    wide.render();
    EXPECT_TRUE(find_grasp(wide.depth_view(), RgbView{}, std::nullopt, Config{}, 6, workspace, &why).empty());
    EXPECT_EQ(why.emptied_by(), "search");
    EXPECT_GT(why.search.too_wide, 0);
    EXPECT_NE(why.summary().find("wider than the opening"), std::string::npos);

    const Scene s = one_box();
    const auto grasps = find_grasp(s.depth_view(), RgbView{}, std::nullopt, Config{}, 6, workspace, &why);
    EXPECT_EQ(why.grasps, static_cast<int>(grasps.size()));
    EXPECT_EQ(why.emptied_by(), "");
    EXPECT_EQ(why.objects, 1);
    EXPECT_GT(why.search.candidates, 0);
    long long accounted = why.search.candidates;
    for (const long long n :
         {why.search.far_side, why.search.no_normal, why.search.corner, why.search.steep_surface, why.search.hole,
          why.search.border, why.search.not_flat, why.search.too_wide, why.search.no_opposite, why.search.width,
          why.search.antipodal, why.search.friction, why.search.partner_corner, why.search.off_object}) {
        accounted += n;
    }
    EXPECT_EQ(accounted, why.search.edge_pixels);  // each edge pixel counted once
}
