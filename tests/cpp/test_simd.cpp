// The AVX2 kernels against their scalar paths: the same bits, stage by stage and end to end.
#include "graspfind/conditioning.hpp"
#include "graspfind/depth.hpp"
#include "graspfind/gradient.hpp"
#include "graspfind/pipeline.hpp"
#include "graspfind/score.hpp"
#include "graspfind/search.hpp"
#include "graspfind/simd.hpp"

#include "random_candidates.hpp"
#include "scenes.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <iterator>
#include <random>
#include <string>
#include <tuple>

using namespace graspfind;

namespace {

// Runs f with AVX2 off, restoring it after.
template <typename F>
auto scalar(F&& f) {
    set_avx2_enabled(false);
    auto result = f();
    set_avx2_enabled(true);
    return result;
}

test::Scene boxes_on_a_tilted_table() {
    test::Scene s;
    s.rows = 150;
    s.cols = 203;  // no multiple of the kernels' widths
    s.tilt_du = 3e-4;
    s.tilt_dv = -1e-4;
    s.boxes = {{60, 60, 45, 30, 0.35}, {140, 90, 30, 50, -0.6, 0.04, 200, 30, 30}, {100, 20, 25, 25, 0.1}};
    s.render();
    return s;
}

bool same_bits(const cv::Mat1f& a, const cv::Mat1f& b) {
    return a.size() == b.size() && std::memcmp(a.data, b.data, a.total() * sizeof(float)) == 0;
}

void expect_same(const std::vector<Grasp>& a, const std::vector<Grasp>& b, const std::string& what) {
    const Eigen::MatrixXd x = grasps_to_array(a), y = grasps_to_array(b);
    ASSERT_EQ(x.rows(), y.rows()) << what;
    EXPECT_EQ(std::memcmp(x.data(), y.data(), static_cast<std::size_t>(x.size()) * sizeof(double)), 0) << what;
}

}  // namespace

TEST(Simd, ScalarPathsGiveTheSameGradientAndEdges) {
    if (!avx2_enabled()) GTEST_SKIP() << "no AVX2 here: only the scalar paths run";
    const test::Scene s = boxes_on_a_tilted_table();
    const Gradient fast = depth_gradient(s.depth_view(), false);
    const Gradient slow = scalar([&] { return depth_gradient(s.depth_view(), false); });
    EXPECT_TRUE(same_bits(fast.gx, slow.gx) && same_bits(fast.gy, slow.gy) &&
                same_bits(fast.magnitude, slow.magnitude));
    std::vector<int> edges;
    find_edges(s.depth_view(), 0.015f, edges);
    const auto scalar_edges = scalar([&] {
        std::vector<int> e;
        find_edges(s.depth_view(), 0.015f, e);
        return e;
    });
    EXPECT_FALSE(edges.empty());
    EXPECT_EQ(edges, scalar_edges);
}

TEST(Simd, ScalarPathsGiveTheSameSmoothing) {
    if (!avx2_enabled()) GTEST_SKIP() << "no AVX2 here: only the scalar paths run";
    // Noisy readings with holes: rows with none (every window full), with a few (windows full
    // and counted in one block of eight), and a hole in every other pixel; widths that leave the
    // kernel a tail, and the default radius beside two others. Among the holes, readings whose
    // units are clamped: beyond an int32 window sum's reach, under half a unit (counted as
    // holes) and NaN (which fill_holes leaves none of: 0 units).
    std::mt19937 rng(17);
    std::normal_distribution<float> noise(0.0f, 0.002f);
    std::uniform_real_distribution<float> uniform(0.0f, 1.0f);
    for (const int cols : {64, 203}) {
        for (const int radius : {kSmoothingRadiusPx, 1, 5}) {
            const int rows = 90;
            std::vector<float> depth(static_cast<std::size_t>(rows * cols));
            for (int r = 0; r < rows; ++r) {
                const float holes = r < 30 ? 0.0f : r < 60 ? 0.03f : 0.5f;
                for (int c = 0; c < cols; ++c) {
                    // Of the holes, half are 0, and the rest each of the odd readings alike.
                    const float odd[] = {1e29f, 2e3f, 3e-6f, std::nanf("")};
                    const float u = uniform(rng);
                    float& z = depth[static_cast<std::size_t>(r * cols + c)];
                    if (u >= holes) {
                        z = 0.6f + 1e-4f * static_cast<float>(c) + noise(rng);
                    } else if (u < holes / 2) {
                        z = 0.0f;
                    } else {
                        z = odd[std::min<std::size_t>(static_cast<std::size_t>((u / holes - 0.5f) * 8.0f), 3)];
                    }
                }
            }
            std::vector<int> edges;
            for (int i = 0; i < rows * cols; i += 97) edges.push_back(i);
            SmoothingScratch scratch;
            std::vector<float> fast = depth;
            smooth_away_from_edges(fast, rows, cols, edges, radius, scratch);
            const std::vector<float> slow = scalar([&] {
                std::vector<float> z = depth;
                smooth_away_from_edges(z, rows, cols, edges, radius, scratch);
                return z;
            });
            EXPECT_NE(fast, depth) << cols << " cols, radius " << radius;
            EXPECT_EQ(std::memcmp(fast.data(), slow.data(), fast.size() * sizeof(float)), 0)
                << cols << " cols, radius " << radius;
        }
    }
}

TEST(Simd, ScalarPathsAndDoubleDepthGiveTheSameHoleFilling) {
    if (!avx2_enabled()) GTEST_SKIP() << "no AVX2 here: only the scalar paths run";
    // Readings with every kind of hole (0, NaN, infinities, negatives, 1e30 and a float under
    // it): rows with none, rows with a few and rows of mostly holes; widths that leave the kernel
    // a tail. The AVX2 copy, the scalar one and the double view's (marked in place on the copy)
    // fill the same pixels with the same bits.
    std::mt19937 rng(23);
    std::uniform_real_distribution<float> uniform(0.0f, 1.0f);
    const float kinds[] = {0.0f, std::nanf(""), INFINITY, -INFINITY, -0.5f, 1e30f, std::nextafter(1e30f, 0.0f)};
    for (const int cols : {8, 61, 203}) {
        const int rows = 45;
        std::vector<float> depth(static_cast<std::size_t>(rows * cols));
        int holes = 0;
        for (int r = 0; r < rows; ++r) {
            const float share = r < 15 ? 0.0f : r < 30 ? 0.05f : 0.6f;
            for (int c = 0; c < cols; ++c) {
                float& z = depth[static_cast<std::size_t>(r * cols + c)];
                z = 0.5f + 1e-3f * static_cast<float>(c % 17) + 1e-4f * static_cast<float>(r);
                if (uniform(rng) < share) {
                    z = kinds[static_cast<std::size_t>(rng() % std::size(kinds))];
                    holes += has_reading(z) ? 0 : 1;
                }
            }
        }
        const std::vector<double> as_double(depth.begin(), depth.end());
        HoleScratch scratch;
        std::vector<float> fast, slow, from_double;
        const FilledHoles f = fill_holes(view_of(depth, rows, cols), fast, scratch);
        const FilledHoles s = scalar([&] { return fill_holes(view_of(depth, rows, cols), slow, scratch); });
        const FilledHoles d = fill_holes(view_of(as_double, rows, cols), from_double, scratch);
        EXPECT_EQ(f.holes, holes) << cols << " cols";
        EXPECT_GT(f.filled, 0) << cols << " cols";
        for (const auto& [other, filled, what] :
             {std::tuple{&slow, s, "scalar"}, std::tuple{&from_double, d, "double view"}}) {
            EXPECT_EQ(filled.holes, f.holes) << what << ", " << cols << " cols";
            EXPECT_EQ(filled.filled, f.filled) << what << ", " << cols << " cols";
            ASSERT_EQ(other->size(), fast.size()) << what;
            EXPECT_EQ(std::memcmp(other->data(), fast.data(), fast.size() * sizeof(float)), 0)
                << what << ", " << cols << " cols";
        }
    }
}

TEST(Simd, ScalarPathsAndDoubleDepthGiveTheSameBlendedSteps) {
    if (!avx2_enabled()) GTEST_SKIP() << "no AVX2 here: only the scalar paths run";
    // The tilted boxes with every side spread over eight pixels, as a sensor's filter spreads
    // them, noise, and holes: the float scan, in AVX2 or a pixel at a time, passes on no fewer
    // pixels than the exact arithmetic, which a double view gets everywhere.
    test::Scene s = boxes_on_a_tilted_table();
    std::vector<float> spread = s.depth;
    std::mt19937 rng(5);
    std::normal_distribution<float> noise(0.0f, 0.0005f);
    std::uniform_real_distribution<float> uniform(0.0f, 1.0f);
    for (int v = 0; v < s.rows; ++v) {
        for (int u = 0; u < s.cols; ++u) {
            float sum = 0.0f;
            for (int k = -4; k < 4; ++k)
                sum += s.depth[static_cast<std::size_t>(v * s.cols + std::clamp(u + k, 0, s.cols - 1))];
            spread[static_cast<std::size_t>(v * s.cols + u)] = uniform(rng) < 0.01f ? 0.0f : sum / 8.0f + noise(rng);
        }
    }
    const DepthView view = view_of(spread, s.rows, s.cols);
    const std::vector<double> wide(spread.begin(), spread.end());
    // Thresholds and noise floors from a few millimetres to past the highest side's half rise,
    // so that some ridges fall just above and below each: a scan that dropped a pixel the exact
    // test passes shows on some of them.
    std::size_t found = 0;
    for (int mm = 4; mm <= 60; mm += 2) {
        for (const double noise_sigma_1m : {0.0, 0.01, 0.05}) {
            const auto blended = [&](const DepthView& depth) {
                std::vector<int> edges;
                add_blended_steps(depth, static_cast<float>(mm) * 1e-3f, noise_sigma_1m, edges);
                return edges;
            };
            const std::vector<int> fast = blended(view);
            found += fast.size();
            const std::string what = std::to_string(mm) + " mm, noise " + std::to_string(noise_sigma_1m);
            EXPECT_EQ(fast, scalar([&] { return blended(view); })) << what;
            EXPECT_EQ(fast, blended(view_of(wide, s.rows, s.cols))) << what;
        }
    }
    EXPECT_GT(found, 1000u);
}

TEST(Simd, ScalarPathsGiveTheSameGraspsWithAndWithoutCameraOrColour) {
    if (!avx2_enabled()) GTEST_SKIP() << "no AVX2 here: only the scalar paths run";
    const test::Scene s = boxes_on_a_tilted_table();
    const Config config;
    for (const bool with_camera : {false, true}) {
        for (const bool with_rgb : {false, true}) {
            const std::optional<Camera> camera =
                with_camera ? std::optional<Camera>(test::camera_for(s)) : std::nullopt;
            const RgbView rgb = with_rgb ? s.rgb_view() : RgbView{};
            const auto fast = find_grasp(s.depth_view(), rgb, camera, config, 12);
            const auto slow = scalar([&] { return find_grasp(s.depth_view(), rgb, camera, config, 12); });
            const std::string what = std::string(with_camera ? "camera" : "no camera") + (with_rgb ? ", rgb" : "");
            EXPECT_FALSE(fast.empty()) << what;
            expect_same(fast, slow, what);
        }
    }
}
