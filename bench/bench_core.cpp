// graspfind_bench: what find_grasp costs, measured against what any depth pipeline pays anyway.
//
// 1. One frame (a .npy float32 depth written by graspfind.bench, or a synthetic table at 0.6 m
//    with boxes): median and worst of k runs after warm-up for each stage and the whole
//    find_grasp, single thread, next to one cv::Sobel pass in x (CV_32F, 3x3) and one copy of the
//    same depth image; find_grasp's time is printed as a ratio to each.
// 2. Similarity scoring alone on synthetic candidate sets of 10^3..10^6 candidates clustered as on
//    real frames (groups on boxes' top faces) at the frame's density and 10x denser: spatial
//    hash vs brute force, scores checked equal first, with the fitted growth exponent.
// 3. Peak memory of one find_grasp call on 640x480 and 3840x2160 synthetic frames, each in a
//    fresh child process (this binary re-executed), from /proc/self/status VmHWM after
//    resetting it through /proc/self/clear_refs.
// Times are ratios within one run on one machine; nothing here passes or fails on speed.
#include "graspfind/conditioning.hpp"
#include "graspfind/gradient.hpp"
#include "graspfind/io.hpp"
#include "graspfind/objects.hpp"
#include "graspfind/pipeline.hpp"
#include "graspfind/score.hpp"
#include "graspfind/search.hpp"
#include "graspfind/select.hpp"
#include "graspfind/spatial_hash.hpp"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <optional>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#ifndef GRASPFIND_BENCH_BUILD_TYPE
#define GRASPFIND_BENCH_BUILD_TYPE "unknown"
#endif

namespace gf = graspfind;
using json = nlohmann::json;

namespace {

// ---------------------------------------------------------------- timing

struct Timing {
    double median_ms = 0.0;
    double worst_ms = 0.0;
    int runs = 0;
};

json to_json(const Timing& t) {
    return {{"median_ms", t.median_ms}, {"worst_ms", t.worst_ms}, {"runs", t.runs}};
}

// Median and worst of `runs` calls after `warmup` untimed ones. The callable stores its result
// outside, so the compiler cannot drop the work.
template <typename F>
Timing time_it(int warmup, int runs, F&& f) {
    for (int i = 0; i < warmup; ++i) f();
    std::vector<double> ms;
    ms.reserve(static_cast<std::size_t>(runs));
    for (int i = 0; i < runs; ++i) {
        const auto start = std::chrono::steady_clock::now();
        f();
        const auto stop = std::chrono::steady_clock::now();
        ms.push_back(std::chrono::duration<double, std::milli>(stop - start).count());
    }
    std::sort(ms.begin(), ms.end());
    const std::size_t n = ms.size();
    Timing t;
    t.runs = runs;
    t.median_ms = n % 2 == 1 ? ms[n / 2] : 0.5 * (ms[n / 2 - 1] + ms[n / 2]);
    t.worst_ms = ms.back();
    return t;
}

// Least-squares slope of log t against log n: t ~ n^slope.
double growth_exponent(const std::vector<double>& n, const std::vector<double>& t) {
    if (n.size() < 2) return std::nan("");
    double mx = 0.0, my = 0.0;
    for (std::size_t i = 0; i < n.size(); ++i) {
        mx += std::log(n[i]);
        my += std::log(t[i]);
    }
    mx /= static_cast<double>(n.size());
    my /= static_cast<double>(n.size());
    double sxy = 0.0, sxx = 0.0;
    for (std::size_t i = 0; i < n.size(); ++i) {
        sxy += (std::log(n[i]) - mx) * (std::log(t[i]) - my);
        sxx += (std::log(n[i]) - mx) * (std::log(n[i]) - mx);
    }
    return sxy / sxx;
}

// ---------------------------------------------------------------- frames

struct Frame {
    int rows = 0, cols = 0;
    std::vector<float> depth;
    std::vector<std::uint8_t> rgb;  // empty: no colour
    gf::Camera camera;
    std::string source;

    gf::DepthView depth_view() const { return gf::view_of(depth, rows, cols); }
    gf::RgbView rgb_view() const { return rgb.empty() ? gf::RgbView{} : gf::view_of(rgb, rows, cols); }
};

// The sim's camera: 60 degrees vertical field of view, principal point at the image centre.
gf::Camera camera_for(int cols, int rows) {
    const double f = 0.5 * rows / std::tan(30.0 * M_PI / 180.0);
    return {f, f, 0.5 * (cols - 1), 0.5 * (rows - 1)};
}

// A camera looking straight down at a grey table 0.6 m away with six 5 cm cubes on it (orange,
// red, yellow; yaws 0..75 degrees), the same metric scene at every resolution, like qhigh. A
// pixel sees a cube's top face where its ray hits it, the table elsewhere (the side walls are
// left out).
Frame synthetic_frame(int cols, int rows) {
    Frame f;
    f.rows = rows;
    f.cols = cols;
    f.camera = camera_for(cols, rows);
    f.source = "synthetic " + std::to_string(cols) + "x" + std::to_string(rows) + ": table at 0.6 m, six 5 cm cubes";
    constexpr double table_m = 0.6, edge_m = 0.05, top_m = table_m - edge_m;
    struct Cube {
        double x, y, yaw;
        std::array<std::uint8_t, 3> rgb;
    };
    const std::array<Cube, 6> cubes = {{{-0.12, -0.07, 0.0, {255, 128, 0}},
                                        {0.0, -0.08, 0.26, {230, 13, 13}},
                                        {0.12, -0.06, 0.52, {255, 230, 0}},
                                        {-0.11, 0.08, 0.79, {255, 128, 0}},
                                        {0.01, 0.07, 1.05, {230, 13, 13}},
                                        {0.13, 0.09, 1.31, {255, 230, 0}}}};
    f.depth.assign(static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols), static_cast<float>(table_m));
    f.rgb.assign(f.depth.size() * 3, 128);
    for (int v = 0; v < rows; ++v) {
        for (int u = 0; u < cols; ++u) {
            const double x = (u - f.camera.cx) * top_m / f.camera.fx, y = (v - f.camera.cy) * top_m / f.camera.fy;
            for (const Cube& c : cubes) {
                const double dx = x - c.x, dy = y - c.y;
                const double a = dx * std::cos(c.yaw) + dy * std::sin(c.yaw);
                const double b = -dx * std::sin(c.yaw) + dy * std::cos(c.yaw);
                if (std::abs(a) > edge_m / 2 || std::abs(b) > edge_m / 2) continue;
                const std::size_t i =
                    static_cast<std::size_t>(v) * static_cast<std::size_t>(cols) + static_cast<std::size_t>(u);
                f.depth[i] = static_cast<float>(top_m);
                std::copy(c.rgb.begin(), c.rgb.end(), f.rgb.begin() + static_cast<std::ptrdiff_t>(3 * i));
                break;
            }
        }
    }
    return f;
}

// A frame from graspfind_io's .npy reader: float32 depth (the Sobel and copy references read it
// as CV_32F) and, optionally, uint8 (H, W, 3) RGB of the same size.
Frame npy_frame(const std::string& depth_path, const std::string& rgb_path) {
    const gf::DepthImage depth = gf::read_depth(depth_path);
    if (depth.data.type() != CV_32FC1) throw std::invalid_argument(depth_path + ": the bench takes float32 depth");
    Frame f;
    f.rows = depth.rows();
    f.cols = depth.cols();
    f.depth.assign(depth.data.begin<float>(), depth.data.end<float>());
    f.source = depth_path;
    if (!rgb_path.empty()) {
        const gf::RgbImage rgb = gf::read_rgb(rgb_path);
        if (rgb.rows() != f.rows || rgb.cols() != f.cols) {
            throw std::invalid_argument(rgb_path + ": rgb must be (H, W, 3) like the depth");
        }
        f.rgb.assign(rgb.data.datastart, rgb.data.dataend);
        f.source += " + " + rgb_path;
    }
    f.camera = camera_for(f.cols, f.rows);
    return f;
}

// ---------------------------------------------------------------- machine

std::string cpu_model() {
    std::ifstream in("/proc/cpuinfo");
    for (std::string line; std::getline(in, line);) {
        if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
    }
    return "unknown";
}

//! The 1-minute load average: other work on the machine makes every figure noisier.
double load_average() {
    std::ifstream in("/proc/loadavg");
    double load = std::nan("");
    in >> load;
    return load;
}

json machine() {
    return {{"cpu", cpu_model()},
            {"load_average_1min", load_average()},
            {"logical_cores", std::thread::hardware_concurrency()},
            {"build_type", GRASPFIND_BENCH_BUILD_TYPE},
#ifdef NDEBUG
            {"assertions", false},
#else
            {"assertions", true},
#endif
            {"compiler", __VERSION__},
            {"opencv", CV_VERSION},
            {"threads", "single (cv::setNumThreads(0))"}};
}

// ---------------------------------------------------------------- density

// Mean number of other candidate centres within radius_px of a candidate, angle and width
// ignored: how crowded the similarity query is. Also the mean support (similar neighbours).
double mean_neighbours(const std::vector<gf::Candidate>& candidates, double radius_px) {
    if (candidates.empty()) return 0.0;
    std::vector<Eigen::Vector2d> centres;
    centres.reserve(candidates.size());
    for (const auto& c : candidates) centres.push_back(c.center);
    const gf::SpatialHash hash(centres, radius_px);
    std::size_t total = 0;
    for (std::size_t i = 0; i < centres.size(); ++i) {
        hash.for_each_near(i, [&](std::size_t j) {
            if (j != i && (centres[i] - centres[j]).squaredNorm() <= radius_px * radius_px) ++total;
        });
    }
    return static_cast<double>(total) / static_cast<double>(candidates.size());
}

double mean_support(const std::vector<gf::Score>& scores) {
    if (scores.empty()) return 0.0;
    double total = 0.0;
    for (const auto& s : scores) total += s.support;
    return total / static_cast<double>(scores.size());
}

// ---------------------------------------------------------------- 1. one frame

json bench_frame(const Frame& f, int warmup, int runs, int n_best) {
    const gf::Config config;
    const gf::DepthView depth = f.depth_view();
    const gf::RgbView rgb = f.rgb_view();
    const std::optional<gf::Camera> camera = f.camera;

    std::vector<int> edges;
    gf::GradientTiles gradient;
    gf::ObjectRegions objects;
    std::vector<gf::Candidate> candidates;
    gf::Similarity similarity;
    std::vector<gf::Score> scores;
    std::vector<gf::Grasp> grasps, found;

    json stages = json::array();
    auto stage = [&](const std::string& name, auto&& work) {
        const Timing t = time_it(warmup, runs, work);
        stages.push_back({{"stage", name}, {"timing", to_json(t)}});
        return t;
    };
    // The stages write into kept buffers, as find_grasp does with its Workspace. The conditioning
    // (noise estimate, supporting plane, holes filled and noise smoothed where the frame needs it)
    // gives the depth and the thresholds the later stages use, as in find_grasp.
    gf::Workspace workspace;
    gf::ConditionedFrame frame;
    stage("condition_frame", [&] { frame = gf::condition_frame(depth, config, workspace); });
    const gf::Config& used = frame.config;
    const std::vector<int> kept_sharp = workspace.edges;  // what a smoothed frame's edges start from
    stage("find_frame_edges", [&] {
        edges = kept_sharp;
        gf::find_frame_edges(frame, edges);
    });
    stage("search_pairs", [&] {  // with the gradient tiles and object regions it reads, afresh as on every frame
        gradient.reset(frame.depth);
        objects.reset(frame.depth, rgb, used, frame.support, camera);
        candidates = gf::search_pairs(frame.depth, edges, gradient, objects, camera, used, frame.support, nullptr,
                                      gf::blend_px_for(frame.noise));
    });
    stage("similarity_for+score_candidates", [&] {
        similarity = gf::similarity_for(candidates, camera, config);
        scores = gf::score_candidates(candidates, similarity);
    });
    stage("select_best",
          [&] { grasps = gf::select_best(candidates, scores, similarity, config.grasps_per_object, n_best); });
    const Timing whole = time_it(warmup, runs, [&] { found = gf::find_grasp(depth, rgb, camera, config, n_best); });

    // The references: what reading the frame once costs.
    const cv::Mat1f src(f.rows, f.cols, const_cast<float*>(f.depth.data()));
    cv::Mat sobel, copy;
    const Timing sobel_t = time_it(warmup, runs, [&] { cv::Sobel(src, sobel, CV_32F, 1, 0, 3); });
    const Timing copy_t = time_it(warmup, runs, [&] { src.copyTo(copy); });
    // What the pipeline's lazy gradient replaces: the whole-image gradient planes.
    gf::Gradient planes;
    const Timing planes_t = time_it(warmup, runs, [&] { gf::depth_gradient(depth, planes, false); });
    std::vector<int> object_ids;
    for (const gf::Candidate& c : candidates) object_ids.push_back(c.object_id);
    std::sort(object_ids.begin(), object_ids.end());
    object_ids.erase(std::unique(object_ids.begin(), object_ids.end()), object_ids.end());

    return {{"source", f.source},
            {"rows", f.rows},
            {"cols", f.cols},
            {"has_rgb", !f.rgb.empty()},
            {"camera", {{"fx", f.camera.fx}, {"fy", f.camera.fy}, {"cx", f.camera.cx}, {"cy", f.camera.cy}}},
            {"candidates", candidates.size()},
            {"objects", object_ids.size()},
            {"grasps", found.size()},
            {"similarity_radius_px", similarity.radius_px},
            {"mean_neighbours_in_radius", mean_neighbours(candidates, similarity.radius_px)},
            {"mean_support", mean_support(scores)},
            {"stages", stages},
            {"find_grasp", to_json(whole)},
            {"sobel_x_3x3", to_json(sobel_t)},
            {"copy", to_json(copy_t)},
            {"whole_image_depth_gradient", to_json(planes_t)},
            {"find_grasp_over_sobel", whole.median_ms / sobel_t.median_ms},
            {"find_grasp_over_copy", whole.median_ms / copy_t.median_ms}};
}

// find_grasp alone, `calls` times with one workspace as a camera loop would: what a sampling
// profiler or callgrind should see, without the other stages' figures around it.
void profile(const Frame& f, int calls, int n_best) {
    const gf::Config config;
    const std::optional<gf::Camera> camera = f.camera;
    std::size_t found = 0;
    for (int i = 0; i < calls; ++i)
        found += gf::find_grasp(f.depth_view(), f.rgb_view(), camera, config, n_best).size();
    if (found == 0) std::fprintf(stderr, "graspfind_bench: no grasps on this frame\n");
}

// ---------------------------------------------------------------- 2. scoring growth

// Candidates as a frame's search leaves them: groups of `per_group` on square top faces of
// side `face_px`, the groups `spacing_px` apart on a square grid, each face at its own yaw; a
// candidate closes across the face along one of its two axes (angle noise 0.03 rad), its
// width the face's side (+-2 px), its centre uniform on the face.
std::vector<gf::Candidate> clustered_candidates(std::size_t n, std::size_t per_group, double face_px, double spacing_px,
                                                std::uint32_t seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> unit(-0.5, 0.5), yaw(0.0, M_PI / 2);
    std::normal_distribution<double> angle_noise(0.0, 0.03);
    const std::size_t groups = (n + per_group - 1) / per_group;
    const auto side = static_cast<std::size_t>(std::ceil(std::sqrt(static_cast<double>(groups))));
    std::vector<gf::Candidate> out(n);
    double group_yaw = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
        const std::size_t g = i / per_group;
        if (i % per_group == 0) group_yaw = yaw(rng);
        const Eigen::Vector2d origin(spacing_px * static_cast<double>(g % side),
                                     spacing_px * static_cast<double>(g / side));
        const double a = unit(rng) * face_px, b = unit(rng) * face_px;
        gf::Candidate& c = out[i];
        c.center = origin + Eigen::Vector2d(a * std::cos(group_yaw) - b * std::sin(group_yaw),
                                            a * std::sin(group_yaw) + b * std::cos(group_yaw));
        const double across = group_yaw + (rng() % 2 == 0 ? 0.0 : M_PI / 2) + angle_noise(rng);
        c.angle = std::fmod(across + 2 * M_PI, M_PI);
        c.width_px = face_px + 4.0 * unit(rng);
        c.depth = 0.55;
        c.object_id = static_cast<int>(g) + 1;
    }
    return out;
}

bool same_scores(const std::vector<gf::Score>& a, const std::vector<gf::Score>& b) {
    if (a.size() != b.size()) return false;
    for (std::size_t i = 0; i < a.size(); ++i) {
        if (a[i].support != b[i].support || a[i].balance_px != b[i].balance_px || a[i].score != b[i].score) {
            return false;
        }
    }
    return true;
}

// The qhigh view's tolerances: 0.03 m and 0.01 m at 0.55 m with the sim's 640x480 camera.
gf::Similarity qhigh_similarity() {
    const gf::Config config;
    const double px_per_m = camera_for(640, 480).fx / 0.55;
    gf::Similarity s;
    s.radius_px = config.similarity_radius_m * px_per_m;
    s.angle_tolerance = config.similarity_angle_tolerance;
    s.width_tolerance_px = config.similarity_width_tolerance_m * px_per_m;
    s.range_weight = config.range_weight;
    return s;
}

json bench_scoring(std::size_t max_n, double brute_force_budget_s, int runs) {
    const gf::Similarity similarity = qhigh_similarity();
    const double face_px = 0.05 * camera_for(640, 480).fx / 0.55;  // a 5 cm cube's top face
    json out = {
        {"similarity_radius_px", similarity.radius_px},
        {"face_px", face_px},
        {"density_definition", "mean number of other candidate centres within one similarity radius of a candidate"},
        {"sets", json::array()}};
    struct Setting {
        std::string name;
        std::size_t per_group;
    };
    // ~70 candidates a cube is what the qhigh frame gives (202 on three cubes).
    for (const Setting& setting : {Setting{"frame-like", 70}, Setting{"10x denser", 700}}) {
        json set = {{"density", setting.name}, {"per_group", setting.per_group}, {"sizes", json::array()}};
        std::vector<double> hash_n, hash_t, brute_n, brute_t;
        double last_brute_s = 0.0;
        std::size_t last_brute_n = 0;
        for (std::size_t n = 1000; n <= max_n; n *= 10) {
            const auto candidates = clustered_candidates(n, setting.per_group, face_px, 4.0 * face_px, 42);
            std::vector<gf::Score> hash_scores, brute_scores;
            // The large sets take seconds a call: fewer runs, no warm-up at 10^6.
            const int k = n >= 100000 ? std::min(runs, 3) : runs;
            const Timing hash =
                time_it(n >= 1000000 ? 0 : 1, k, [&] { hash_scores = gf::score_candidates(candidates, similarity); });
            json row = {{"n", n},
                        {"mean_neighbours_in_radius", mean_neighbours(candidates, similarity.radius_px)},
                        {"mean_support", mean_support(hash_scores)},
                        {"hash", to_json(hash)}};
            if (n >= 10000) {
                hash_n.push_back(static_cast<double>(n));
                hash_t.push_back(hash.median_ms);
            }
            // Brute force is O(n^2): estimate this size from the last one before running it.
            const double estimate_s =
                last_brute_n == 0
                    ? 0.0
                    : last_brute_s * std::pow(static_cast<double>(n) / static_cast<double>(last_brute_n), 2);
            row["brute_force_estimate_s"] = estimate_s;
            if (estimate_s < brute_force_budget_s) {
                const auto start = std::chrono::steady_clock::now();
                brute_scores = gf::score_candidates_brute_force(candidates, similarity);
                const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
                if (!same_scores(hash_scores, brute_scores)) {
                    throw std::runtime_error("spatial hash scores differ from brute force at n = " + std::to_string(n) +
                                             " (" + setting.name + ")");
                }
                row["brute_force"] = {{"ms", 1000.0 * s}, {"runs", 1}};
                row["scores_equal"] = true;
                row["brute_over_hash"] = 1000.0 * s / hash.median_ms;
                brute_n.push_back(static_cast<double>(n));
                brute_t.push_back(1000.0 * s);
                last_brute_s = s;
                last_brute_n = n;
            }
            set["sizes"].push_back(row);
        }
        set["hash_growth_exponent_1e4_1e6"] = growth_exponent(hash_n, hash_t);
        set["brute_force_growth_exponent"] = growth_exponent(brute_n, brute_t);
        out["sets"].push_back(set);
    }
    return out;
}

// ---------------------------------------------------------------- 3. peak memory

long status_kib(const std::string& field) {
    std::ifstream in("/proc/self/status");
    for (std::string line; std::getline(in, line);) {
        if (line.rfind(field + ":", 0) == 0) return std::stol(line.substr(field.size() + 1));
    }
    return -1;
}

// In the child: one find_grasp on a fresh synthetic frame, VmHWM reset just before it.
int memory_child(int cols, int rows) {
    cv::setNumThreads(0);
    const Frame f = synthetic_frame(cols, rows);
    const gf::Config config;
    bool reset = false;
    {
        std::ofstream clear("/proc/self/clear_refs");
        clear << "5";  // resets VmHWM to the current VmRSS (Linux >= 4.0)
        clear.flush();
        reset = static_cast<bool>(clear);
    }
    const long before = reset ? status_kib("VmRSS") : status_kib("VmHWM");
    const auto grasps = gf::find_grasp(f.depth_view(), f.rgb_view(), f.camera, config, 6);
    const long peak = status_kib("VmHWM");
    std::printf("%ld %ld %d %zu\n", before, peak, reset ? 1 : 0, grasps.size());
    return 0;
}

json bench_memory(const std::vector<std::array<int, 2>>& sizes) {
    char self[4096];
    const ssize_t len = readlink("/proc/self/exe", self, sizeof self - 1);
    if (len <= 0) return {{"error", "cannot find /proc/self/exe"}};
    self[len] = '\0';
    json out = json::array();
    for (const auto& [cols, rows] : sizes) {
        const std::string cmd =
            std::string("'") + self + "' --memory-child " + std::to_string(cols) + "x" + std::to_string(rows);
        FILE* pipe = popen(cmd.c_str(), "r");
        long before = -1, peak = -1;
        int reset = 0;
        std::size_t grasps = 0;
        const bool ok = pipe && std::fscanf(pipe, "%ld %ld %d %zu", &before, &peak, &reset, &grasps) == 4;
        if (pipe) pclose(pipe);
        const double input_mib = static_cast<double>(cols) * rows * (4 + 3) / (1024.0 * 1024.0);
        if (!ok) {
            out.push_back({{"cols", cols}, {"rows", rows}, {"error", "child failed"}});
            continue;
        }
        out.push_back({{"cols", cols},
                       {"rows", rows},
                       {"input_mib", input_mib},
                       {"peak_extra_mib", static_cast<double>(peak - before) / 1024.0},
                       {"peak_rss_mib", static_cast<double>(peak) / 1024.0},
                       {"grasps", grasps},
                       {"method", reset ? "VmHWM - VmRSS, VmHWM reset by /proc/self/clear_refs before the call"
                                        : "VmHWM after - VmHWM before (clear_refs unavailable)"}});
    }
    return out;
}

// ---------------------------------------------------------------- output

void print_timing_row(const std::string& name, const json& t, double whole_ms) {
    std::printf("  %-34s %10.3f %10.3f %8.1f%%\n", name.c_str(), t["median_ms"].get<double>(),
                t["worst_ms"].get<double>(), 100.0 * t["median_ms"].get<double>() / whole_ms);
}

void print_frame(const char* title, const json& f) {
    const double whole = f["find_grasp"]["median_ms"].get<double>();
    std::printf("%s: %s (%dx%d), %zu candidates on %d objects, radius %.1f px, %.1f neighbours in radius\n", title,
                f["source"].get<std::string>().c_str(), f["cols"].get<int>(), f["rows"].get<int>(),
                f["candidates"].get<std::size_t>(), f["objects"].get<int>(), f["similarity_radius_px"].get<double>(),
                f["mean_neighbours_in_radius"].get<double>());
    std::printf("  %-34s %10s %10s %9s\n", "stage (ms)", "median", "worst", "of whole");
    for (const json& s : f["stages"]) print_timing_row(s["stage"].get<std::string>(), s["timing"], whole);
    print_timing_row("find_grasp (whole)", f["find_grasp"], whole);
    print_timing_row("cv::Sobel x, CV_32F, 3x3", f["sobel_x_3x3"], whole);
    print_timing_row("copy of the depth image", f["copy"], whole);
    print_timing_row("(depth_gradient, all planes)", f["whole_image_depth_gradient"], whole);
    std::printf("  find_grasp / Sobel = %.1f, find_grasp / copy = %.1f\n\n", f["find_grasp_over_sobel"].get<double>(),
                f["find_grasp_over_copy"].get<double>());
}

void print_report(const json& r) {
    const json& m = r["machine"];
    std::printf(
        "graspfind_bench\n  cpu: %s, %u logical cores, load average %.2f; build: %s (assertions %s), %s, OpenCV %s; "
        "%s\n\n",
        m["cpu"].get<std::string>().c_str(), m["logical_cores"].get<unsigned>(), m["load_average_1min"].get<double>(),
        m["build_type"].get<std::string>().c_str(), m["assertions"].get<bool>() ? "on" : "off",
        m["compiler"].get<std::string>().c_str(), m["opencv"].get<std::string>().c_str(),
        m["threads"].get<std::string>().c_str());

    print_frame("1. Frame", r["frame"]);
    if (r.contains("large_frame")) print_frame("1b. Large frame", r["large_frame"]);

    if (r.contains("scoring")) {
        const json& s = r["scoring"];
        std::printf(
            "2. Similarity scoring alone (radius %.1f px, candidates in groups on %.0f px faces; density = %s)\n",
            s["similarity_radius_px"].get<double>(), s["face_px"].get<double>(),
            s["density_definition"].get<std::string>().c_str());
        for (const json& set : s["sets"]) {
            std::printf("  %s (%zu a group)\n", set["density"].get<std::string>().c_str(),
                        set["per_group"].get<std::size_t>());
            std::printf("  %10s %10s %10s %12s %14s %10s %6s\n", "n", "density", "support", "hash ms", "brute ms",
                        "brute/hash", "equal");
            for (const json& row : set["sizes"]) {
                const bool ran = row.contains("brute_force");
                char brute[64], ratio[32];
                if (ran) {
                    std::snprintf(brute, sizeof brute, "%.1f", row["brute_force"]["ms"].get<double>());
                    std::snprintf(ratio, sizeof ratio, "%.0f", row["brute_over_hash"].get<double>());
                } else {
                    std::snprintf(brute, sizeof brute, "skip(~%.0fs)", row["brute_force_estimate_s"].get<double>());
                    std::snprintf(ratio, sizeof ratio, "-");
                }
                std::printf("  %10zu %10.1f %10.1f %12.3f %14s %10s %6s\n", row["n"].get<std::size_t>(),
                            row["mean_neighbours_in_radius"].get<double>(), row["mean_support"].get<double>(),
                            row["hash"]["median_ms"].get<double>(), brute, ratio, ran ? "yes" : "-");
            }
            std::printf("  growth exponent: hash %.2f (1e4..1e6), brute force %.2f (sizes run)\n",
                        set["hash_growth_exponent_1e4_1e6"].get<double>(),
                        set["brute_force_growth_exponent"].get<double>());
        }
        std::printf("\n");
    }
    if (r.contains("memory")) {
        std::printf("3. Peak memory of one find_grasp call (fresh child process per size)\n");
        for (const json& m_row : r["memory"]) {
            if (m_row.contains("error")) {
                std::printf("  %dx%d: %s\n", m_row["cols"].get<int>(), m_row["rows"].get<int>(),
                            m_row["error"].get<std::string>().c_str());
                continue;
            }
            std::printf("  %4dx%-4d  input %7.1f MiB  peak extra %7.1f MiB  (%.1fx input)  [%s]\n",
                        m_row["cols"].get<int>(), m_row["rows"].get<int>(), m_row["input_mib"].get<double>(),
                        m_row["peak_extra_mib"].get<double>(),
                        m_row["peak_extra_mib"].get<double>() / m_row["input_mib"].get<double>(),
                        m_row["method"].get<std::string>().c_str());
        }
    }
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"graspfind_bench: per-stage times, scoring growth and peak memory of find_grasp"};
    std::string depth_path, rgb_path, json_path, memory_child_size;
    std::optional<double> fx, fy, cx, cy;
    int runs = 21, warmup = 3, n_best = 6, opencv_threads = 0, profile_calls = 0;
    std::size_t max_candidates = 1000000;
    double brute_force_budget_s = 60.0;
    bool frame_only = false, quick = false;
    app.add_option("--depth", depth_path, "depth .npy, float32 (H, W) metres; default: a synthetic 640x480 frame")
        ->check(CLI::ExistingFile);
    app.add_option("--rgb", rgb_path, "rgb .npy, uint8 (H, W, 3)")->check(CLI::ExistingFile);
    app.add_option("--fx", fx, "camera focal length, px (default: 60 degree vertical field of view)");
    app.add_option("--fy", fy);
    app.add_option("--cx", cx);
    app.add_option("--cy", cy);
    app.add_option("--repeats", runs, "timed runs per figure (median and worst)")->check(CLI::PositiveNumber);
    app.add_option("--warmup", warmup, "untimed runs before each figure")->check(CLI::NonNegativeNumber);
    app.add_option("--max-candidates", max_candidates, "largest scoring set (powers of ten from 1000)");
    app.add_option("--brute-force-budget", brute_force_budget_s, "skip a brute-force size estimated above this, s");
    app.add_option("--opencv-threads", opencv_threads,
                   "cv::setNumThreads: 0 single thread (default), -1 OpenCV's default, as the Python module runs");
    app.add_flag("--frame-only", frame_only, "only the frame figures (no scoring growth, no memory)");
    app.add_flag("--quick", quick, "5 runs, scoring up to 10^4, no memory: a smoke run");
    app.add_option("--profile", profile_calls,
                   "only call find_grasp this many times on the frame, print nothing: a loop for perf or callgrind")
        ->check(CLI::PositiveNumber);
    app.add_option("--json", json_path, "also write the figures as JSON to this file");
    app.add_option("--memory-child", memory_child_size, "internal: measure one find_grasp at COLSxROWS")->group("");
    CLI11_PARSE(app, argc, argv);

    try {
        if (!memory_child_size.empty()) {
            const auto x = memory_child_size.find('x');
            return memory_child(std::stoi(memory_child_size.substr(0, x)), std::stoi(memory_child_size.substr(x + 1)));
        }
        if (opencv_threads >= 0) cv::setNumThreads(opencv_threads);
        if (quick) {
            runs = std::min(runs, 5);
            warmup = std::min(warmup, 1);
            max_candidates = std::min<std::size_t>(max_candidates, 10000);
        }
        Frame frame = depth_path.empty() ? synthetic_frame(640, 480) : npy_frame(depth_path, rgb_path);
        if (fx) frame.camera.fx = *fx;
        if (fy) frame.camera.fy = *fy;
        if (cx) frame.camera.cx = *cx;
        if (cy) frame.camera.cy = *cy;
        if (profile_calls > 0) {
            profile(frame, profile_calls, n_best);
            return 0;
        }

        json report = {{"machine", machine()}};
        report["machine"]["threads"] = opencv_threads == 0 ? "single (cv::setNumThreads(0))"
                                       : opencv_threads < 0
                                           ? "OpenCV default (" + std::to_string(cv::getNumThreads()) + " threads)"
                                           : std::to_string(opencv_threads) + " OpenCV threads";
        report["frame"] = bench_frame(frame, warmup, runs, n_best);
        if (!frame_only) {
            report["scoring"] = bench_scoring(max_candidates, brute_force_budget_s, runs);
            if (!quick) {
                report["large_frame"] = bench_frame(synthetic_frame(3840, 2160), 1, std::min(runs, 5), n_best);
                report["memory"] = bench_memory({{640, 480}, {3840, 2160}});
            }
        }
        print_report(report);
        if (!json_path.empty()) {
            std::ofstream out(json_path);
            out << report.dump(2) << "\n";
            if (!out) throw std::runtime_error(json_path + ": cannot write");
        }
    } catch (const std::exception& e) {
        std::fprintf(stderr, "graspfind_bench: %s\n", e.what());
        return 1;
    }
    return 0;
}
