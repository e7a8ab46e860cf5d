#include "graspfind/pipeline.hpp"

#include "graspfind/depth.hpp"
#include "graspfind/clearance.hpp"
#include "graspfind/geometry.hpp"
#include "graspfind/gradient.hpp"
#include "graspfind/objects.hpp"
#include "graspfind/score.hpp"
#include "graspfind/search.hpp"
#include "graspfind/select.hpp"
#include "graspfind/units.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cstdlib>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace graspfind {
namespace {

std::string shape(int rows, int cols) {
    return "(" + std::to_string(rows) + ", " + std::to_string(cols) + ")";
}

}  // namespace

void check_pixel_budget(int rows, int cols, const Config& config) {
    if (static_cast<long long>(rows) * cols > config.max_pixels) {
        throw std::invalid_argument(
            "depth: " + std::to_string(cols) + " x " + std::to_string(rows) +
            " pixels is over the pixel budget of max_pixels = " + std::to_string(config.max_pixels));
    }
}

void check_inputs(const DepthView& depth, const RgbView& rgb, const std::optional<Camera>& camera,
                  const Config& config) {
    if (depth.data == nullptr || depth.empty()) {
        throw std::invalid_argument("depth: the image is empty " + shape(depth.rows, depth.cols));
    }
    check_pixel_budget(depth.rows, depth.cols, config);
    check_depth_units(depth);  // millimetres read as metres would find nothing, silently
    if (rgb.data != nullptr && (rgb.rows != depth.rows || rgb.cols != depth.cols)) {
        throw std::invalid_argument("rgb: shape " + shape(rgb.rows, rgb.cols) + " does not match depth " +
                                    shape(depth.rows, depth.cols));
    }
    if (camera) {
        validate(*camera);
        if (camera->width > 0 && (camera->width != depth.cols || camera->height != depth.rows)) {
            throw std::invalid_argument("camera: intrinsics of a " + std::to_string(camera->width) + " x " +
                                        std::to_string(camera->height) + " image, but depth has shape " +
                                        shape(depth.rows, depth.cols));
        }
    }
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

namespace {

// Whether every pixel has a reading (a row with a hole ends the scan): then no hole needs filling.
bool all_valid(const DepthView& depth) {
    for (int r = 0; r < depth.rows; ++r) {
        if (depth.type == DepthType::float32 && depth.rows_contiguous()) {
            // A whole row without a branch a pixel, so the compiler vectorises it: this scan is
            // the one pass a clean frame gets, and all_of's early exit cost a sixth of such a frame.
            const float* row = depth.row<float>(r);
            int valid = 0;
            for (int c = 0; c < depth.cols; ++c) valid += has_reading(row[c]);
            if (valid != depth.cols) return false;
        } else {
            for (int c = 0; c < depth.cols; ++c) {
                if (!valid_depth(depth.at(r, c))) return false;
            }
        }
    }
    return true;
}

// The candidates' distinct objects (numbered 1..n by the search).
int object_count(const std::vector<Candidate>& candidates) {
    int most = 0;
    for (const Candidate& c : candidates) most = std::max(most, c.object_id);
    return most;
}

// A contact must be on a measured surface: where holes were filled, the candidates with a contact
// on a filled pixel are dropped (counted as holes), and the objects renumbered 1..n in order.
void drop_contacts_on_holes(std::vector<Candidate>& candidates, const DepthView& raw, SearchCounts* counts) {
    const auto measured = [&](const Eigen::Vector2i& p) { return valid_depth(raw.at(p.y(), p.x())); };
    const auto before = candidates.size();
    candidates.erase(std::remove_if(candidates.begin(), candidates.end(),
                                    [&](const Candidate& c) { return !measured(c.p1) || !measured(c.p2); }),
                     candidates.end());
    if (candidates.size() == before) return;
    if (counts) {
        const auto dropped = static_cast<long long>(before - candidates.size());
        counts->hole += dropped;
        counts->candidates -= dropped;
    }
    std::vector<int> number(static_cast<std::size_t>(object_count(candidates)) + 1, 0);
    for (const Candidate& c : candidates) number[static_cast<std::size_t>(c.object_id)] = 1;
    int next = 0;
    for (int& n : number) n = n ? ++next : 0;
    for (Candidate& c : candidates) c.object_id = number[static_cast<std::size_t>(c.object_id)];
}

}  // namespace

ConditionedFrame condition_frame(const DepthView& depth, const Config& config, Workspace& workspace) {
    ConditionedFrame frame;
    frame.depth = depth;
    // The noise and the plane from the raw readings. RANSAC's band must hold the table's own
    // noise: at least 2.5 sigma.
    frame.noise = estimate_noise(depth);
    const double sigma = frame.noise.sigma_m();
    frame.support = fit_support_plane(depth, std::max(config.foreground_min_height_m / 2.0, 2.5 * sigma));
    frame.config = adapted_to_noise(config, sigma);
    const bool smooth = sigma > kSmoothAboveSigmaM;
    // A clean, quiet frame is read as it is, to the bit: all_valid's scan is its one pass. Any other
    // is copied by fill_holes, whose pass counts the readings too (a noisy frame is not scanned
    // first, one with holes only up to its first hole).
    const long long pixels = static_cast<long long>(depth.rows) * depth.cols;
    if (!smooth && all_valid(depth)) {
        frame.valid_pixels = pixels;
        return frame;
    }
    const FilledHoles holes = fill_holes(depth, workspace.conditioned, workspace.holes);
    frame.valid_pixels = pixels - holes.holes;
    frame.filled_pixels = holes.filled;
    const DepthView conditioned = view_of(workspace.conditioned, depth.rows, depth.cols);
    if (smooth) {
        // Only steps are kept sharp: a slope's window mean is the slope itself, and what the
        // noise alone made an edge is what the smoothing is for. They stay in workspace.edges for
        // find_frame_edges.
        find_steps(conditioned, static_cast<float>(frame.config.edge_threshold), frame.noise.sigma_1m, workspace.edges);
        smooth_away_from_edges(workspace.conditioned, depth.rows, depth.cols, workspace.edges, kSmoothingRadiusPx,
                               workspace.smoothing);
        frame.smoothed = true;
    }
    frame.depth = conditioned;
    return frame;
}

void find_frame_edges(const ConditionedFrame& frame, std::vector<int>& edges) {
    const auto threshold = static_cast<float>(frame.config.edge_threshold);
    if (frame.smoothed) {
        // The smoothing left each kept step's window as it was, so those steps are edges still,
        // with the same gradient, and a second full pass would find few others (1-18 in 1,000-1,300
        // on the active-stereo views, each beside a kept step). Their slopes beside, read again
        // on the smoothed depth, drop the few that were slopes under the noise.
        keep_steps(frame.depth, threshold, edges, frame.noise.sigma_1m);
    } else {
        find_steps(frame.depth, threshold, frame.noise.sigma_1m, edges);
    }
    // A sensor's blended step is an edge band two to four pixels wide, whose every pixel started
    // the same pair again (an active-stereo frame: 1,266 edge pixels and 677 candidates on three
    // boxes, against 954 and 269 clean). It blends them at any noise, smoothed or not (active
    // stereo from a low camera, 0.47 mm: 2,236 edge pixels and 1,179 candidates, against 1,657 and
    // 467 clean). A rendered step is one or two pixels wide: clean frames keep their edges.
    // A sensor's filter may spread a step wider than any central difference sees: those are
    // found over a wider span (add_blended_steps).
    if (from_a_sensor(frame.noise)) {
        keep_ridges(frame.depth, edges, frame.config.flatness_tolerance_m);
        add_blended_steps(frame.depth, threshold, frame.noise.sigma_1m, edges);
    }
}

std::vector<Candidate> find_candidates(const DepthView& depth, const RgbView& rgb, const std::optional<Camera>& camera,
                                       const Config& config) {
    return find_candidates(depth, rgb, camera, config, thread_workspace());
}

namespace {

// find_candidates on inputs its caller checked, with the conditioned frame it searched left in
// `frame` (the poses read it).
std::vector<Candidate> candidates_of(const DepthView& depth, const RgbView& rgb, const std::optional<Camera>& camera,
                                     const Config& config, Workspace& workspace, Explanation* explanation,
                                     ConditionedFrame& frame) {
    frame = condition_frame(depth, config, workspace);
    const Config& used = frame.config;
    find_frame_edges(frame, workspace.edges);
    workspace.gradient.reset(frame.depth);
    workspace.objects.reset(frame.depth, rgb, used, frame.support, camera);
    // The search reads the plane only with a camera: that rule is its own (search_pairs).
    SearchCounts* counts = explanation ? &explanation->search : nullptr;
    std::vector<Candidate> candidates =
        search_pairs(frame.depth, workspace.edges, workspace.gradient, workspace.objects, camera, used, frame.support,
                     counts, blend_px_for(frame.noise));
    if (frame.filled_pixels > 0) drop_contacts_on_holes(candidates, depth, counts);
    if (explanation) {
        Explanation& e = *explanation;
        e.pixels = static_cast<long long>(depth.rows) * depth.cols;
        e.valid_pixels = frame.valid_pixels;
        e.filled_pixels = frame.filled_pixels;
        e.smoothed = frame.smoothed;
        e.noise = frame.noise;
        e.support_plane = frame.support;
        e.edge_threshold = used.edge_threshold;
        e.flatness_tolerance_m = used.flatness_tolerance_m;
        e.foreground_min_height_m = used.foreground_min_height_m;
        e.objects = object_count(candidates);
    }
    return candidates;
}

}  // namespace

std::vector<Candidate> find_candidates(const DepthView& depth, const RgbView& rgb, const std::optional<Camera>& camera,
                                       const Config& config, Workspace& workspace, Explanation* explanation) {
    check_inputs(depth, rgb, camera, config);
    ConditionedFrame frame;
    return candidates_of(depth, rgb, camera, config, workspace, explanation, frame);
}

namespace {

// The config the clearance stage tests the fingers with. A sensor blends each depth step over up
// to blend_px pixels (conditioning.hpp), and the search puts a contact on the first unblended
// pixel inside them (search.cpp, surface_start): the object's true side may lie that far outside
// each contact, where the frame shows no obstacle. So the fingers open that much wider before
// they descend: blend_px pixels' footprint a side, at the frame's median depth. A rendered frame
// (blend_px 0) keeps the config's margin.
Config clearance_config(const Config& config, const ConditionedFrame& frame, const std::optional<Camera>& camera) {
    Config c = config;
    const int blend_px = blend_px_for(frame.noise);
    c.clearance_margin_px += blend_px;
    if (camera && frame.noise.reference_m > 0.0)
        c.clearance_margin_m += blend_px * frame.noise.reference_m / camera->fx;
    return c;
}

}  // namespace

std::vector<Grasp> find_grasp(const DepthView& depth, const RgbView& rgb, const std::optional<Camera>& camera,
                              const Config& config, int n_best, Workspace& workspace, Explanation* explanation) {
    check_inputs(depth, rgb, camera, config);  // the one check of a call; n_best is select_best's to check
    if (explanation) *explanation = Explanation{};
    ConditionedFrame frame;
    std::vector<Candidate> candidates = candidates_of(depth, rgb, camera, config, workspace, explanation, frame);
    // Clearance on the depth the search read: on every candidate when it is required (those that
    // fail are dropped before they lend support to others), else on the grasps returned only.
    const std::optional<Eigen::Vector3d> down = camera ? frame.support.normal(*camera) : std::nullopt;
    const Config fingers = clearance_config(config, frame, camera);
    const int dropped = config.require_clearance ? drop_blocked(candidates, frame.depth, camera, fingers, down) : 0;
    if (explanation) {
        explanation->clearance_rejected = dropped;
        explanation->clearance_margin_m = fingers.clearance_margin_m;
    }
    const Similarity similarity = similarity_for(candidates, camera, config);
    const std::vector<Score> scores = score_candidates(candidates, similarity);
    std::vector<Grasp> grasps;
    if (config.require_clearance) {
        grasps = select_best(candidates, scores, similarity, config.grasps_per_object, n_best);
    } else {
        // The fingers are tested as the grasps are chosen, and those that fit come first, each part
        // in score order: a user takes the first grasp, and one the fingers cannot reach (a pinch
        // from rim to base, a finger on a neighbour) is the worse grasp whatever its support; the
        // next one that fits takes its place and its object's quota. None is dropped (that is
        // require_clearance's): where too few fit, those that do not fill the list after them.
        int tested = 0, failed = 0;
        grasps = select_fitting(candidates, scores, similarity, config.grasps_per_object, n_best, [&](Grasp& g) {
            check_clearance(g, frame.depth, camera, fingers, down);
            ++tested;
            failed += g.clearance_passed ? 0 : 1;
            return g.clearance_passed;
        });
        if (explanation) {
            explanation->clearance_tested = tested;
            explanation->clearance_failed = failed;
        }
    }
    if (camera) {
        // The pose from the depth the search read: filled and smoothed where it was conditioned.
        for (Grasp& g : grasps) attach_pose(g, frame.depth, *camera);
    }
    if (explanation) explanation->grasps = static_cast<int>(grasps.size());
    return grasps;
}

std::string Explanation::emptied_by() const {
    if (grasps > 0) return "";
    if (valid_pixels == 0) return "depth";
    if (search.edge_pixels == 0) return "edges";
    return "search";
}

std::string Explanation::summary() const {
    std::ostringstream s;
    s << "depth: " << valid_pixels << " of " << pixels << " pixels have a reading, " << filled_pixels
      << " filled from the far side of their hole" << (smoothed ? ", flat regions smoothed" : "") << "\n";
    s << "noise: " << noise.sigma_m() * 1000.0 << " mm at " << noise.reference_m << " m (" << noise.sigma_1m * 1000.0
      << " mm at 1 m, z^2 model, from " << noise.samples << " patches)\n";
    s << "thresholds used: edge " << edge_threshold << " m/px, flatness " << flatness_tolerance_m * 1000.0
      << " mm, foreground " << foreground_min_height_m * 1000.0 << " mm, clearance margin "
      << clearance_margin_m * 1000.0 << " mm; supporting plane " << (support_plane_found() ? "found" : "not found")
      << "\n";
    s << "edges: " << search.edge_pixels << " pixels\n";
    const std::pair<const char*, long long> rejections[] = {{"far side of the step", search.far_side},
                                                            {"no normal", search.no_normal},
                                                            {"corner at p1", search.corner},
                                                            {"surface too steep", search.steep_surface},
                                                            {"hole", search.hole},
                                                            {"image border", search.border},
                                                            {"not flat", search.not_flat},
                                                            {"wider than the opening", search.too_wide},
                                                            {"no opposite normal", search.no_opposite},
                                                            {"width", search.width},
                                                            {"antipodal", search.antipodal},
                                                            {"friction", search.friction},
                                                            {"corner at p2", search.partner_corner},
                                                            {"off any object", search.off_object},
                                                            {"on a fixture", search.fixture}};
    s << "search: " << search.candidates << " candidates; rejected:";
    for (const auto& [name, count] : rejections) {
        if (count > 0) s << " " << name << " " << count << ";";
    }
    if (clearance_tested > 0) {
        s << "\nclearance: " << clearance_tested << " candidates' fingers tested as the grasps were chosen; "
          << clearance_failed << " did not fit and gave their place";
    } else {
        s << "\nclearance: " << clearance_rejected << " candidates dropped, the fingers would not fit";
    }
    s << "\nobjects: " << objects << ", grasps: " << grasps;
    if (!emptied_by().empty()) s << " (emptied by the " << emptied_by() << " stage)";
    return s.str();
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
    // The surface the gripper straddles, fitted between the contacts; the normal at the centre
    // where too little of it has readings (a thin wall, a narrow rim).
    auto normal = grasp.approach;
    if (!normal) normal = normal_between(depth, camera, grasp.p1.cast<double>(), grasp.p2.cast<double>());
    if (!normal) normal = surface_normal(depth, camera, u, v);
    if (const auto& n = normal) {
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

void attach_world_poses(std::vector<Grasp>& grasps, const Eigen::Matrix4d& camera_pose) {
    check_rigid(camera_pose, "camera_pose");
    for (Grasp& g : grasps) {
        if (g.pose) g.pose_world = Eigen::Matrix4d(camera_pose * *g.pose);
    }
}

Eigen::MatrixXd grasps_to_array(const std::vector<Grasp>& grasps) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    Eigen::MatrixXd out(static_cast<Eigen::Index>(grasps.size()),
                        static_cast<Eigen::Index>(grasp_array_columns().size()));
    for (std::size_t i = 0; i < grasps.size(); ++i) {
        const Grasp& g = grasps[i];
        Eigen::Vector3d position = Eigen::Vector3d::Constant(nan);
        Eigen::Vector4d quaternion = Eigen::Vector4d::Constant(nan);
        if (g.pose) {
            position = g.pose->topRightCorner<3, 1>();
            quaternion = quaternion_xyzw(g.pose->topLeftCorner<3, 3>());
        }
        out.row(static_cast<Eigen::Index>(i)) << g.center.x(), g.center.y(), g.angle, g.width_px, g.score, g.support,
            g.object_id, g.depth, g.width_m.value_or(nan), g.p1.x(), g.p1.y(), g.p2.x(), g.p2.y(), g.pose ? 1.0 : 0.0,
            g.quality, position.transpose(), quaternion.transpose();
    }
    return out;
}

}  // namespace graspfind
