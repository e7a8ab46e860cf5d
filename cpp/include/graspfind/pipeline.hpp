// The whole findGrasp pipeline (conditioning -> gradient -> search -> score -> select) and what
// belongs to no single stage: input checks, the grasps' metric width and 3-D pose, the flat array
// form, and the explanation of a frame's result.
#pragma once

#include "graspfind/conditioning.hpp"
#include "graspfind/gradient.hpp"
#include "graspfind/objects.hpp"
#include "graspfind/search.hpp"
#include "graspfind/types.hpp"

#include <Eigen/Core>

#include <array>
#include <optional>
#include <string>
#include <vector>

namespace graspfind {

// Throws std::invalid_argument naming depth and max_pixels when rows x cols is over the budget.
void check_pixel_budget(int rows, int cols, const Config& config);

// Throws std::invalid_argument naming the argument: empty depth, a frame over the pixel budget, rgb of another size, a
// bad camera or config.
void check_inputs(const DepthView& depth, const RgbView& rgb, const std::optional<Camera>& camera,
                  const Config& config);

// What the pipeline keeps from one frame to the next: the edge list, the gradient tiles and the
// object regions. Kept, they are allocated once, not touched fresh (page-faulted) on every
// frame. One Workspace serves one call at a time: give each thread its own.
struct Workspace {
    std::vector<int> edges;
    GradientTiles gradient;
    ObjectRegions objects;
    std::vector<float> conditioned;  // the conditioned depth, where the frame needed conditioning
    HoleScratch holes;               // fill_holes' scratch
    SmoothingScratch smoothing;
};

// A frame made ready for the search (conditioning.hpp): the depth it reads (the caller's, or
// the workspace's conditioned copy where holes were filled or noise smoothed), the supporting
// plane, the estimated noise and the config with its noise-derived thresholds.
struct ConditionedFrame {
    DepthView depth;
    SupportPlane support;
    NoiseEstimate noise;
    Config config;
    long long valid_pixels = 0;  //!< the given depth's pixels with a reading
    int filled_pixels = 0;
    bool smoothed = false;  //!< noise smoothed away from the steps, left in workspace.edges
};
ConditionedFrame condition_frame(const DepthView& depth, const Config& config, Workspace& workspace);

// The edge pixels the search starts from, into `edges`: find_steps at the frame's thresholds,
// and on a sensor's frame (from_a_sensor) keep_ridges, each blended step one ridge wide. On a
// smoothed frame `edges` must hold the steps condition_frame kept sharp (it leaves them in
// workspace.edges), and is narrowed in place: no second pass over the frame.
void find_frame_edges(const ConditionedFrame& frame, std::vector<int>& edges);

// What the pipeline made of one frame, stage by stage, so that an empty result says which stage
// emptied it and why: the readings, the conditioning, the thresholds used, the search's
// rejections by test, the objects and the grasps.
struct Explanation {
    long long pixels = 0;
    long long valid_pixels = 0;
    int filled_pixels = 0;
    bool smoothed = false;
    NoiseEstimate noise;
    SupportPlane support_plane;  //!< the plane the object test and the approach read (found or not)
    bool support_plane_found() const { return support_plane.found; }
    double edge_threshold = 0.0;  //!< as used, after adapted_to_noise
    double flatness_tolerance_m = 0.0;
    double foreground_min_height_m = 0.0;
    double clearance_margin_m = 0.0;  //!< as used: the config's, plus a sensor's blended band (find_grasp)
    SearchCounts search;
    int clearance_rejected = 0;  //!< candidates whose fingers would not fit (when require_clearance)
    // Without require_clearance, the candidates whose fingers were tested as the grasps were chosen
    // (select_fitting), and how many of them did not fit: each gave its place to the next.
    int clearance_tested = 0;
    int clearance_failed = 0;
    int objects = 0;  //!< distinct objects among the candidates
    int grasps = 0;
    //! The stage that left nothing ("depth", "edges", "search"), or "" where grasps were found.
    std::string emptied_by() const;
    //! A few lines for a person: each stage's count, the rejections by test, the noise.
    std::string summary() const;
};

// The calling thread's own Workspace, kept for the thread's lifetime (thread_local, so calls
// from different threads never share one). What the overloads without a Workspace use.
Workspace& thread_workspace();

// The whole candidate stage from the images: conditioning, edges, supporting plane, search
// (with its gradient tiles and object regions), inputs checked. The buffers live in the calling
// thread's workspace, or in the one given; `explanation`, where given, receives the counts.
std::vector<Candidate> find_candidates(const DepthView& depth, const RgbView& rgb, const std::optional<Camera>& camera,
                                       const Config& config);
std::vector<Candidate> find_candidates(const DepthView& depth, const RgbView& rgb, const std::optional<Camera>& camera,
                                       const Config& config, Workspace& workspace, Explanation* explanation = nullptr);

// The n_best best grasps of the frame, best first: select_fitting's with the clearance test, so
// those that pass it come before those that do not, each part by score, and one that fails gives
// its place to the next that passes (with require_clearance the failing ones are dropped before
// scoring instead, and the rest are select_best's). With a camera each grasp also has width_m
// and pose (camera frame). All-invalid depth gives no grasps, not an error.
std::vector<Grasp> find_grasp(const DepthView& depth, const RgbView& rgb, const std::optional<Camera>& camera,
                              const Config& config, int n_best = 6);
//! The same, with the caller's Workspace (results identical), and the explanation where asked.
std::vector<Grasp> find_grasp(const DepthView& depth, const RgbView& rgb, const std::optional<Camera>& camera,
                              const Config& config, int n_best, Workspace& workspace,
                              Explanation* explanation = nullptr);

// The grasp's pose in the camera frame: origin at the 3-D midpoint of the two contacts,
// z the approach direction (the grasp's own approach where the clearance stage chose one; else
// into the surface between the contacts along its normal, fitted to the depths there; the viewing
// ray where they are missing), x the closing direction p1 -> p2 made orthogonal to z, y = z x x.
// Also sets width_m, the 3-D distance between the contacts.
void attach_pose(Grasp& grasp, const DepthView& depth, const Camera& camera);

// Sets pose_world = camera_pose * pose on every grasp with a pose; camera_pose is the camera's
// pose in the world (camera to world), checked to be rigid (errors start with "camera_pose").
void attach_world_poses(std::vector<Grasp>& grasps, const Eigen::Matrix4d& camera_pose);

// One row per grasp, the columns named by grasp_array_columns(): the fields of Grasp, has_pose
// (1 or 0), and the camera-frame pose as position x_m, y_m, z_m and quaternion qx, qy, qz, qw
// (ROS's order, w >= 0); NaN where a grasp has no width_m or pose.
inline const std::array<std::string, 22>& grasp_array_columns() {
    static const std::array<std::string, 22> names = {
        "u",    "v",    "angle",    "width_px", "score", "support", "object_id", "depth", "width_m", "p1_u", "p1_v",
        "p2_u", "p2_v", "has_pose", "quality",  "x_m",   "y_m",     "z_m",       "qx",    "qy",      "qz",   "qw"};
    return names;
}
Eigen::MatrixXd grasps_to_array(const std::vector<Grasp>& grasps);

}  // namespace graspfind
