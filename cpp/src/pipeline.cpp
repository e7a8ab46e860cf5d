#include "graspfind/pipeline.hpp"

#include "graspfind/geometry.hpp"
#include "graspfind/gradient.hpp"
#include "graspfind/objects.hpp"
#include "graspfind/score.hpp"
#include "graspfind/search.hpp"
#include "graspfind/select.hpp"

#include <Eigen/Geometry>

#include <cmath>
#include <limits>
#include <stdexcept>

namespace graspfind {
namespace {

std::string shape(int rows, int cols) {
    return "(" + std::to_string(rows) + ", " + std::to_string(cols) + ")";
}

}  // namespace

void check_inputs(const DepthView& depth, const RgbView& rgb, const std::optional<Camera>& camera,
                  const Config& config) {
    if (depth.data == nullptr || depth.empty()) {
        throw std::invalid_argument("depth: the image is empty " + shape(depth.rows, depth.cols));
    }
    if (rgb.data != nullptr && (rgb.rows != depth.rows || rgb.cols != depth.cols)) {
        throw std::invalid_argument("rgb: shape " + shape(rgb.rows, rgb.cols) + " does not match depth " +
                                    shape(depth.rows, depth.cols));
    }
    if (camera) validate(*camera);
    validate(config);
    resolved_object_test(config, rgb);  // throws when colour is asked for without rgb
}

Workspace& thread_workspace() {
    thread_local Workspace workspace;
    return workspace;
}

std::vector<Grasp> find_grasp(const DepthView& depth, const RgbView& rgb, const std::optional<Camera>& camera,
                              const Config& config, int n_best) {
    return find_grasp(depth, rgb, camera, config, n_best, thread_workspace());
}

std::vector<Grasp> find_grasp(const DepthView& depth, const RgbView& rgb, const std::optional<Camera>& camera,
                              const Config& config, int n_best, Workspace& workspace) {
    if (n_best < 1) {
        check_inputs(depth, rgb, camera, config);
        throw std::invalid_argument("n_best: must be at least 1, got " + std::to_string(n_best));
    }
    const std::vector<Candidate> candidates = find_candidates(depth, rgb, camera, config, workspace);
    const Similarity similarity = similarity_for(candidates, camera, config);
    const std::vector<Score> scores = score_candidates(candidates, similarity);
    std::vector<Grasp> grasps = select_best(candidates, scores, similarity, config.grasps_per_object, n_best);
    if (camera) {
        for (Grasp& g : grasps) attach_pose(g, depth, *camera);
    }
    return grasps;
}

void attach_pose(Grasp& grasp, const DepthView& depth, const Camera& camera) {
    const auto p1 = point_at(depth, camera, grasp.p1.x(), grasp.p1.y());
    const auto p2 = point_at(depth, camera, grasp.p2.x(), grasp.p2.y());
    if (!p1 || !p2) return;  // the search only emits contacts on valid depth
    grasp.width_m = (*p2 - *p1).norm();

    // The midpoint of the contacts in 3-D: under perspective the image midpoint is not its image.
    const Eigen::Vector3d origin = (*p1 + *p2) / 2.0;
    const int u = static_cast<int>(std::lround(grasp.center.x())), v = static_cast<int>(std::lround(grasp.center.y()));
    Eigen::Vector3d approach = origin.normalized();  // the viewing ray, if no normal
    if (const auto n = surface_normal(depth, camera, u, v)) {
        approach = n->dot(origin) > 0.0 ? *n : Eigen::Vector3d(-*n);  // into the surface, away from the camera
    }
    Eigen::Vector3d closing = *p2 - *p1;
    closing -= closing.dot(approach) * approach;
    if (!(closing.norm() > 0.0)) return;
    closing.normalize();

    Eigen::Matrix4d pose = Eigen::Matrix4d::Identity();
    pose.block<3, 1>(0, 0) = closing;
    pose.block<3, 1>(0, 1) = approach.cross(closing);
    pose.block<3, 1>(0, 2) = approach;
    pose.block<3, 1>(0, 3) = origin;
    grasp.pose = pose;
}

Eigen::MatrixXd grasps_to_array(const std::vector<Grasp>& grasps) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    Eigen::MatrixXd out(static_cast<Eigen::Index>(grasps.size()),
                        static_cast<Eigen::Index>(grasp_array_columns().size()));
    for (std::size_t i = 0; i < grasps.size(); ++i) {
        const Grasp& g = grasps[i];
        out.row(static_cast<Eigen::Index>(i)) << g.center.x(), g.center.y(), g.angle, g.width_px, g.score, g.support,
            g.object_id, g.depth, g.width_m.value_or(nan), g.p1.x(), g.p1.y(), g.p2.x(), g.p2.y(), g.pose ? 1.0 : 0.0;
    }
    return out;
}

}  // namespace graspfind
