// The whole findGrasp pipeline (gradient -> search -> score -> select) and what belongs to no
// single stage: input checks, the grasps' metric width and 3-D pose, and the flat array form.
#pragma once

#include "graspfind/gradient.hpp"
#include "graspfind/objects.hpp"
#include "graspfind/types.hpp"

#include <Eigen/Core>

#include <array>
#include <optional>
#include <string>
#include <vector>

namespace graspfind {

// Throws std::invalid_argument naming the argument: empty depth, rgb of another size, a bad
// camera or config.
void check_inputs(const DepthView& depth, const RgbView& rgb, const std::optional<Camera>& camera,
                  const Config& config);

// What the pipeline keeps from one frame to the next: the edge list, the gradient tiles and the
// object regions. Kept, they are allocated once, not touched fresh (page-faulted) on every
// frame. One Workspace serves one call at a time: give each thread its own.
struct Workspace {
    std::vector<int> edges;
    GradientTiles gradient;
    ObjectRegions objects;
};

// The calling thread's own Workspace, kept for the thread's lifetime (thread_local, so calls
// from different threads never share one). What the overloads without a Workspace use.
Workspace& thread_workspace();

// The n_best best grasps of the frame, best first. With a camera each grasp also has width_m
// and pose (camera frame). All-invalid depth gives no grasps, not an error.
std::vector<Grasp> find_grasp(const DepthView& depth, const RgbView& rgb, const std::optional<Camera>& camera,
                              const Config& config, int n_best = 6);
//! The same, with the caller's Workspace (results identical).
std::vector<Grasp> find_grasp(const DepthView& depth, const RgbView& rgb, const std::optional<Camera>& camera,
                              const Config& config, int n_best, Workspace& workspace);

// The grasp's pose in the camera frame: origin at the 3-D midpoint of the two contacts,
// z the approach direction (into the surface along its normal, estimated from the depths
// around the centre; the viewing ray where they are missing), x the closing direction p1 -> p2
// made orthogonal to z, y = z x x. Also sets width_m, the 3-D distance between the contacts.
void attach_pose(Grasp& grasp, const DepthView& depth, const Camera& camera);

// One row per grasp, the columns named by grasp_array_columns().
inline const std::array<std::string, 14>& grasp_array_columns() {
    static const std::array<std::string, 14> names = {"u",       "v",         "angle", "width_px", "score",
                                                      "support", "object_id", "depth", "width_m",  "p1_u",
                                                      "p1_v",    "p2_u",      "p2_v",  "has_pose"};
    return names;
}
Eigen::MatrixXd grasps_to_array(const std::vector<Grasp>& grasps);

}  // namespace graspfind
