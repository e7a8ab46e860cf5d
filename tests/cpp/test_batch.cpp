// The batch runner and find_grasp_batch: every frame once, in input order, exactly find_grasp's
// results on any number of threads, and errors named by the frame before any work. Run under
// ThreadSanitizer too (README "Many frames").
#include "graspfind/batch.hpp"

#include "error_of.hpp"
#include "scenes.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <random>
#include <stdexcept>
#include <vector>

namespace graspfind {
namespace {

std::vector<test::Scene> scenes(int count) {
    std::vector<test::Scene> out;
    for (int i = 0; i < count; ++i) {
        test::Scene s;
        s.rows = 200 + 10 * (i % 3);  // frames of different sizes, large enough for a noise estimate
        s.cols = 280 + 20 * (i % 2);
        s.boxes = {{40.0 + i, 50.0, 30.0, 36.0, 0.3 * i}, {105.0, 55.0 + i, 26.0, 40.0, -0.2 * i}};
        s.render();
        if (i % 2 == 1) {  // sensor-like noise (1 mm) and dropouts: the conditioning's paths too
            std::mt19937 rng(static_cast<unsigned>(i));
            std::normal_distribution<float> noise(0.0f, 0.001f);
            for (float& z : s.depth) z = rng() % 200 == 0 ? 0.0f : z + noise(rng);
        }
        out.push_back(s);
    }
    return out;
}

std::vector<BatchFrame> frames_of(const std::vector<test::Scene>& scenes, const std::optional<Camera>& camera) {
    std::vector<BatchFrame> frames;
    for (const test::Scene& s : scenes) frames.push_back({s.depth_view(), s.rgb_view(), camera, std::nullopt});
    return frames;
}

TEST(ForEachFrame, RunsEveryIndexOnceOnAnyNumberOfThreads) {
    for (int threads : {1, 2, 3, 8}) {
        std::vector<std::atomic<int>> runs(37);
        for_each_frame(runs.size(), threads, [&](std::size_t i, Workspace&) { ++runs[i]; });
        for (std::size_t i = 0; i < runs.size(); ++i) EXPECT_EQ(runs[i].load(), 1) << "threads " << threads;
    }
    for_each_frame(0, 4, [](std::size_t, Workspace&) { FAIL() << "no index to run"; });
}

TEST(ForEachFrame, RethrowsTheLowestIndexThatThrew) {
    for (int threads : {1, 2, 4}) {
        const std::string message = error_of([&] {
            for_each_frame(50, threads, [](std::size_t i, Workspace&) {
                if (i == 7 || i == 9) throw std::invalid_argument("frame " + std::to_string(i));
            });
        });
        EXPECT_EQ(message, "frame 7") << "threads " << threads;
    }
}

TEST(ForEachFrame, RejectsThreadsOutOfRangeNamingThem) {
    const auto none = [](std::size_t, Workspace&) {};
    EXPECT_EQ(error_of([&] { for_each_frame(3, 0, none); }), "threads: must be between 1 and 256, got 0");
    EXPECT_EQ(error_of([&] { for_each_frame(3, 257, none); }), "threads: must be between 1 and 256, got 257");
}

TEST(FindGraspBatch, EqualsFindGraspOnEveryFrameOnAnyNumberOfThreads) {
    const std::vector<test::Scene> s = scenes(9);
    const Camera camera{300.0, 300.0, 79.5, 59.5};
    const Config config;
    for (const std::optional<Camera>& cam : {std::optional<Camera>{}, std::optional<Camera>{camera}}) {
        const std::vector<BatchFrame> frames = frames_of(s, cam);
        std::vector<Eigen::MatrixXd> want;
        for (const BatchFrame& f : frames)
            want.push_back(grasps_to_array(find_grasp(f.depth, f.rgb, f.camera, config, 6)));
        for (int threads : {1, 2, 4}) {
            std::vector<Explanation> explanations;
            const auto got = find_grasp_batch(frames, config, 6, threads, &explanations);
            ASSERT_EQ(got.size(), frames.size());
            ASSERT_EQ(explanations.size(), frames.size());
            EXPECT_TRUE(explanations[1].smoothed && explanations[1].filled_pixels > 0) << "the noisy frames";
            for (std::size_t i = 0; i < frames.size(); ++i) {
                EXPECT_FALSE(got[i].empty()) << "frame " << i;
                const Eigen::MatrixXd g = grasps_to_array(got[i]);
                ASSERT_EQ(g.rows(), want[i].rows()) << "frame " << i << ", threads " << threads;
                // NaN (no pose) compares equal to NaN here, and every other cell bit for bit.
                EXPECT_TRUE((g.array() == want[i].array() || (g.array().isNaN() && want[i].array().isNaN())).all())
                    << "frame " << i << ", threads " << threads;
                EXPECT_EQ(explanations[i].grasps, static_cast<int>(got[i].size()));
            }
        }
    }
}

TEST(FindGraspBatch, NamesTheFirstBadFrameBeforeAnyWork) {
    const std::vector<test::Scene> s = scenes(4);
    std::vector<BatchFrame> frames = frames_of(s, std::nullopt);
    const std::vector<std::uint8_t> small_rgb(10 * 10 * 3, 0);
    frames[2].rgb = view_of(small_rgb, 10, 10);
    EXPECT_EQ(error_of([&] { find_grasp_batch(frames, Config{}, 6, 2); }).rfind("frame 2: rgb: shape (10, 10)", 0), 0u);
    frames[2].rgb = {};
    frames[3].camera_pose = Eigen::Matrix4d::Identity();
    EXPECT_EQ(error_of([&] { find_grasp_batch(frames, Config{}, 6, 2); }),
              "frame 3: camera_pose: needs a camera (the poses come from it)");
    EXPECT_EQ(error_of([&] { find_grasp_batch(frames, Config{}, 0, 2); }), "n_best: must be at least 1, got 0");
}

}  // namespace
}  // namespace graspfind
