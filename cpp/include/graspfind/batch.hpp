// Many frames in one process: find_grasp on each of them, on several threads, each thread with
// its own Workspace (pipeline.hpp). The one thread runner that graspfind_cpp.find_grasp_batch and
// graspfind_cli's folder and glob runs share.
#pragma once

#include "graspfind/pipeline.hpp"
#include "graspfind/types.hpp"

#include <Eigen/Core>

#include <cstddef>
#include <functional>
#include <optional>
#include <vector>

namespace graspfind {

//! More threads than this is a mistake, not a machine (the threads would only wait on each other).
inline constexpr int kMaxBatchThreads = 256;

// Throws std::invalid_argument naming threads unless 1 <= threads <= kMaxBatchThreads.
void check_threads(int threads);

// Runs job(i, workspace) once for every i in [0, count) on min(threads, count) threads, the
// calling thread one of them. Indices are handed out in increasing order as threads come free,
// so frames of unequal cost still keep every thread busy; each thread passes its own Workspace
// (thread_workspace()). When a job throws, no further index is started, the running ones finish,
// and the exception of the lowest index that threw is rethrown on the calling thread.
void for_each_frame(std::size_t count, int threads, const std::function<void(std::size_t, Workspace&)>& job);

// One frame of a batch: find_grasp's arguments. The views must outlive the call.
struct BatchFrame {
    DepthView depth;
    RgbView rgb;
    std::optional<Camera> camera;
    std::optional<Eigen::Matrix4d> camera_pose;  //!< camera to world: adds pose_world (needs camera)
};

// find_grasp on every frame, on `threads` threads: result i is exactly what
// find_grasp(frames[i].depth, frames[i].rgb, frames[i].camera, config, n_best) returns (with
// attach_world_poses where camera_pose is given), in input order. Every frame is checked
// (check_inputs, the camera pose) before any is searched, so a bad frame costs no work: it throws
// std::invalid_argument "frame I: " followed by the check's message. `explanations`, where given,
// receives each frame's Explanation.
std::vector<std::vector<Grasp>> find_grasp_batch(const std::vector<BatchFrame>& frames, const Config& config,
                                                 int n_best, int threads,
                                                 std::vector<Explanation>* explanations = nullptr);

}  // namespace graspfind
