#include "graspfind/clearance.hpp"

#include "graspfind/depth.hpp"

#include "graspfind/geometry.hpp"
#include "graspfind/gradient.hpp"
#include "graspfind/pipeline.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

namespace graspfind {
namespace {

// A finger's path projected into the image: the convex hull of its box's corners (at most 8).
struct Polygon {
    std::array<Eigen::Vector2d, 8> corners;
    int n = 0;
    Polygon() { corners.fill(Eigen::Vector2d::Zero()); }
    void add(const Eigen::Vector2d& p) { corners[static_cast<std::size_t>(n++)] = p; }
};

double cross(const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

// The convex hull of the points, counter-clockwise (Andrew's monotone chain).
Polygon convex_hull(Polygon points) {
    auto* first = points.corners.data();
    std::sort(first, first + points.n,
              [](const auto& a, const auto& b) { return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y()); });
    std::array<Eigen::Vector2d, 17> storage;
    storage.fill(Eigen::Vector2d::Zero());
    Eigen::Vector2d* chain = storage.data();
    int k = 0;
    for (int i = 0; i < points.n; ++i) {
        while (k >= 2 && cross(chain[k - 2], chain[k - 1], first[i]) <= 0.0) --k;
        chain[k++] = first[i];
    }
    for (int i = points.n - 2, lower = k + 1; i >= 0; --i) {
        while (k >= lower && cross(chain[k - 2], chain[k - 1], first[i]) <= 0.0) --k;
        chain[k++] = first[i];
    }
    Polygon hull;
    for (int i = 0; i < std::min(k - 1, 8); ++i) hull.add(chain[i]);
    return hull;
}

constexpr double kFar = 1e9;  // pixels: no finger path reaching this far is ever tested pixel by pixel

// Calls visit(u, v) for the pixel centres inside the convex polygon that lie in the image, row by
// row; stops early when visit returns false.
template <typename Visit>
void for_each_pixel_in(const Polygon& hull, int rows, int cols, Visit&& visit) {
    if (hull.n < 3) return;
    struct Edge {
        double y0, y1, x0, dx_dy;
    };
    std::array<Edge, 8> edges;
    int n_edges = 0;
    double top = HUGE_VAL, bottom = -HUGE_VAL;
    for (int i = 0; i < hull.n; ++i) {
        const Eigen::Vector2d& a = hull.corners[static_cast<std::size_t>(i)];
        const Eigen::Vector2d& b = hull.corners[static_cast<std::size_t>((i + 1) % hull.n)];
        top = std::min(top, a.y());
        bottom = std::max(bottom, a.y());
        // Horizontal edges are skipped: their ends are the ends of the edges beside them.
        if (a.y() == b.y()) continue;
        const Eigen::Vector2d& lo = a.y() < b.y() ? a : b;
        const Eigen::Vector2d& hi = a.y() < b.y() ? b : a;
        edges[static_cast<std::size_t>(n_edges++)] = {lo.y(), hi.y(), lo.x(), (hi.x() - lo.x()) / (hi.y() - lo.y())};
    }
    if (!(top >= -kFar && bottom <= kFar)) return;  // NaN, or corners out of all reach: no pixel
    const int v0 = std::max(0, static_cast<int>(std::ceil(std::max(top, -1.0))));
    const int v1 = std::min(rows - 1, static_cast<int>(std::floor(std::min(bottom, static_cast<double>(rows)))));
    for (int v = v0; v <= v1; ++v) {
        double left = HUGE_VAL, right = -HUGE_VAL;
        for (int i = 0; i < n_edges; ++i) {
            const Edge& e = edges[static_cast<std::size_t>(i)];
            if (v < e.y0 || v > e.y1) continue;
            const double u = e.x0 + (v - e.y0) * e.dx_dy;
            left = std::min(left, u);
            right = std::max(right, u);
        }
        if (!(left <= right)) continue;
        const int u0 = std::max(0, static_cast<int>(std::ceil(std::max(left, -1.0))));
        const int u1 = std::min(cols - 1, static_cast<int>(std::floor(std::min(right, static_cast<double>(cols)))));
        for (int u = u0; u <= u1; ++u) {
            if (!visit(u, v)) return;
        }
    }
}

// A reading under a finger's path: how far out from the grasp's origin along the closing line
// (on the finger's side) and how far down the approach (the grasp frame's x and z).
struct Obstacle {
    double out, down;
};

// How fingers fit along a grasp frame: the opening they descend at (metres and pixels) and how
// far below the contacts they get (closing depth before the floor at 0). Not built: no frame.
struct FingerFit {
    bool built = false;
    double pre = 0.0, pre_px = 0.0, free = 0.0;
};

// With a camera: the finger boxes in the grasp frame of attach_pose, projected into the image.
// The fingers first try the nominal opening; stopped short of finger_depth_m there, they try
// wider ones, a pixel's footprint apart, up to a second clearance margin a side (and the maximum
// opening), and keep the narrowest at which they reach full depth, else the one at which they get
// deepest. A sensor's silhouette is ragged by a pixel or two (lateral noise, flying pixels), so a
// contact may lie a few millimetres inside the object's outline, and the nominal fingers strike
// the outline's true edge. No further: a finger moved well beyond its contact would close on
// whatever it passed (a ledge, a wall, a neighbour), not on the contact.
FingerFit fingers_fit(const Grasp& frame, const DepthView& depth, const Camera& camera, const Config& config) {
    FingerFit fit;
    if (!frame.pose || !frame.width_m) return fit;
    fit.built = true;
    const double nominal = std::min(*frame.width_m + 2.0 * config.clearance_margin_m, config.max_opening_m);
    const Eigen::Matrix3d R = frame.pose->block<3, 3>(0, 0);
    const Eigen::Vector3d origin = frame.pose->block<3, 1>(0, 3);
    const Eigen::Vector3d closing = R.col(0), across = R.col(1), approach = R.col(2);
    const double d = config.finger_depth_m, t = config.finger_thickness_m, w = config.finger_pad_width_m;
    // The path's top along the approach: the finger's whole length above its tips (at least the
    // contacts' height d above them). Seen at a slant, what stands in the path above the pad (a
    // neighbour's flank, a wall) projects onto other pixels than the pad's box does.
    const double top = std::min(-d, d - config.finger_length_m);

    // q = R^T (P - origin) for the point P seen at (u, v) with depth z: P = z * ray(u, v), and
    // R^T ray is affine in u and v, so each reading costs a few multiply-adds.
    const Eigen::Vector3d per_u = R.transpose() * Eigen::Vector3d(1.0 / camera.fx, 0.0, 0.0);
    const Eigen::Vector3d per_v = R.transpose() * Eigen::Vector3d(0.0, 1.0 / camera.fy, 0.0);
    const Eigen::Vector3d at_0 = R.transpose() * Eigen::Vector3d(-camera.cx / camera.fx, -camera.cy / camera.fy, 1.0);
    const Eigen::Vector3d shift = R.transpose() * origin;
    // A reading samples a pixel's footprint: the surface it saw may reach up to a pixel beyond it,
    // and a curved flank seen from above has its widest line between two readings. So the fingers
    // are tested grown by a pixel's pitch at the grasp's depth, on every pixel: a pad edge that
    // misses the last reading of a mug's handle or a capsule's flank by less than a pixel strikes it.
    const double pitch = origin.z() / camera.fx;
    // What a finger whose inner face lies anywhere from `inner` to `outer` out from the origin
    // covers, grown by the pitch: from..to along the closing line, half_width across it.
    struct Sweep {
        double from, to;
    };
    const auto sweep = [&](double inner, double outer) { return Sweep{inner - pitch, outer + t + pitch}; };
    // Across the closing line the pad has no margin of its own but this: where the hand lands is
    // known to a millimetre or two (calibration, the arm), however fine the pixels. At 1280 x 960
    // a pixel's pitch alone (0.7 mm) let a pad beside a mug's handle graze its body.
    const double half_width = w / 2.0 + std::max(pitch, config.lateral_margin_m);

    // Calls visit(q) for each reading q (in the grasp frame) in the footprint of the box
    // [x0, x1] x [-half_y, half_y] x [z0, z1] of the grasp frame (its extent across the approach)
    // above its deepest face (q.z < z1): what the box strikes coming down to there. A reading
    // beside the footprint that only hides part of the path from the camera (the grasped body
    // seen along a ray tilted from the approach, mostly) is not. The box's projection bounds the
    // pixels read; with the approach away from the camera a reading in the footprint is nearer
    // the camera than its deepest corner, so a farther one (the table, the grasped object's top:
    // most of a palm's 3,000-10,000 pixels) is skipped on its depth alone. False when the box
    // reaches behind the camera or out of all reach; stops early when visit returns false.
    const auto for_each_reading = [&](double x0, double x1, double half_y, double z0, double z1, const auto& visit) {
        Polygon corners;
        double nearer_than = approach.z() > 0.0 ? -HUGE_VAL : HUGE_VAL;
        for (const double x : {x0, x1}) {
            for (const double y : {-half_y, half_y}) {
                const Eigen::Vector3d base = origin + x * closing + y * across;
                if (approach.z() > 0.0) nearer_than = std::max(nearer_than, (base + z1 * approach).z());
                for (const double z : {z0, z1}) {
                    const Eigen::Vector3d p = base + z * approach;
                    if (!(p.z() > 0.0)) return false;  // the path reaches behind the camera
                    const Eigen::Vector2d pixel = project(camera, p);
                    if (!(pixel.cwiseAbs().maxCoeff() <= kFar)) return false;  // out of all reach
                    corners.add(pixel);
                }
            }
        }
        const double x_lo = std::min(x0, x1), x_hi = std::max(x0, x1);
        for_each_pixel_in(convex_hull(corners), depth.rows, depth.cols, [&](int u, int v) {
            const double z = depth.at(v, u);
            if (!(z < nearer_than) || !valid_depth(z)) return true;
            const Eigen::Vector3d ray = at_0 + u * per_u + v * per_v;  // the grasp frame's step per metre of z
            const Eigen::Vector3d q = z * ray - shift;                 // the reading in the grasp frame
            if (q.x() < x_lo || q.x() > x_hi || std::abs(q.y()) > half_y || q.z() >= z1) return true;
            return visit(q);
        });
        return true;
    };
    // Calls strike(obstacle) for each reading under either finger's path with its inner face
    // anywhere from `inner` to `outer` out from the origin: the region both fingers sweep. False
    // when a path reaches behind the camera or out of all reach (then no opening passes); stops
    // early when strike returns false.
    const auto scan = [&](double inner, double outer, const auto& strike) {
        const Sweep swept = sweep(inner, outer);
        for (const double side : {-1.0, 1.0}) {
            bool more = true;
            // The box runs from `from` out, so a reading in the closing stroke between the pad and
            // the contact, which the pad meets as it closes, is not struck.
            const bool seen =
                for_each_reading(side * swept.from, side * swept.to, half_width, top, d, [&](const Eigen::Vector3d& q) {
                    more = strike(Obstacle{side * q.x(), q.z()});
                    return more;
                });
            if (!seen) return false;
            if (!more) break;
        }
        return true;
    };
    // The palm, palm_width_m along the closing line and the pads' width across it, its underside
    // finger_length_m above the tips, comes down the approach from approach_distance_m back and
    // stops on the first reading in its footprint above that underside's final place: the tips
    // then end finger_length_m below the reading. (A low camera sees a tall neighbour beside the
    // grasp that the fingers pass but the palm, as wide as the widest opening, strikes; a tilted
    // approach starts the gripper over what stands beside the object.) Returns how far below the
    // contacts the palm lets the tips get, at most d. The part of its path behind the camera
    // (a close camera: 16 cm of path is more than some see), where no reading lies, is left out.
    const auto palm_limit = [&]() {
        double limit = d;
        if (!(config.palm_width_m > 0.0)) return limit;
        const double half_x = config.palm_width_m / 2.0 + pitch, underside = d - config.finger_length_m;
        double from = underside - config.approach_distance_m;
        if (approach.z() > 0.0) {  // going back along the approach comes nearer the camera
            constexpr double kNearestM = 0.01;
            for (const double x : {-half_x, half_x}) {
                for (const double y : {-half_width, half_width}) {
                    const double base = (origin + x * closing + y * across).z();
                    from = std::max(from, (kNearestM - base) / approach.z());
                }
            }
        }
        if (!(from < underside)) return limit;
        for_each_reading(-half_x, half_x, half_width, from, underside, [&](const Eigen::Vector3d& q) {
            limit = std::min(limit, q.z() + config.finger_length_m);
            return limit > 0.0;
        });
        return limit;
    };

    // How far down fingers opened to 2 * half get, among the obstacles.
    const auto depth_at = [&](const std::vector<Obstacle>& obstacles, double half) {
        const Sweep finger = sweep(half, half);
        double free = d;
        for (const Obstacle& o : obstacles) {
            if (o.out >= finger.from && o.out <= finger.to) free = std::min(free, o.down);
        }
        return free;
    };

    // The opening's report, in metres and pixels (the nominal one for a test that fails outright).
    const auto report_opening = [&](double pre) {
        fit.pre = pre;
        const Eigen::Vector3d pad_1 = origin - pre / 2.0 * closing, pad_2 = origin + pre / 2.0 * closing;
        fit.pre_px = pad_1.z() > 0.0 && pad_2.z() > 0.0 ? (project(camera, pad_2) - project(camera, pad_1)).norm()
                                                        : pre * camera.fx / origin.z();
    };
    report_opening(nominal);
    double pre = nominal, free = d;
    if (!scan(nominal / 2.0, nominal / 2.0, [&](const Obstacle& o) {
            free = std::min(free, o.down);
            return free > 0.0;
        })) {
        return fit;
    }
    const double widest = std::min(config.max_opening_m, nominal + 2.0 * config.clearance_margin_m) / 2.0;
    if (free < d && nominal / 2.0 < widest) {
        std::vector<Obstacle> obstacles;
        scan(nominal / 2.0, widest, [&](const Obstacle& o) {
            obstacles.push_back(o);
            return true;
        });
        for (double half = nominal / 2.0 + pitch; half <= widest && free < d; half += pitch) {
            const double wider = depth_at(obstacles, half);
            if (wider > free) free = wider, pre = 2.0 * half;
        }
    }
    if (pre != nominal) report_opening(pre);
    // The palm can only stop fingers that get below the contacts (its path is 5x theirs in pixels).
    fit.free = std::max(0.0, free > 0.0 ? std::min(free, palm_limit()) : free);
    return fit;
}

// The fingers along the surface's normal (attach_pose's), and where they are stopped short, along
// `down` made perpendicular to the closing line, if that is a different approach within 60
// degrees of down: the one along which they get deeper, kept in c.approach.
void check_with_camera(Candidate& c, const DepthView& depth, const Camera& camera, const Config& config,
                       const std::optional<Eigen::Vector3d>& down) {
    c.approach.reset();
    Grasp frame;
    static_cast<Candidate&>(frame) = c;
    attach_pose(frame, depth, camera);
    FingerFit fit = fingers_fit(frame, depth, camera, config);
    const auto p1 = point_at(depth, camera, c.p1.x(), c.p1.y()), p2 = point_at(depth, camera, c.p2.x(), c.p2.y());
    if (fit.built && fit.free < config.finger_depth_m && down && p1 && p2 && *p1 != *p2) {
        const Eigen::Vector3d line = (*p2 - *p1).normalized();
        const Eigen::Vector3d from_above = *down - down->dot(line) * line;
        const Eigen::Vector3d surface = frame.pose->block<3, 1>(0, 2);
        constexpr double kMinSine = 0.5, kSameCosine = 0.99985;  // 60 degrees from down; 1 degree
        if (from_above.norm() >= kMinSine && std::abs(from_above.normalized().dot(surface)) < kSameCosine) {
            Grasp other = frame;
            other.approach = from_above.normalized();
            attach_pose(other, depth, camera);
            const FingerFit along = fingers_fit(other, depth, camera, config);
            if (along.built && along.free > fit.free) fit = along, frame = other;
        }
    }
    if (frame.pose) c.approach = Eigen::Vector3d(frame.pose->block<3, 1>(0, 2));  // the pose's, not fitted twice
    c.closing_depth_m = 0.0;
    c.clearance_passed = false;
    c.pre_grasp_opening_m.reset();
    c.pre_grasp_opening_px = 0.0;
    if (!fit.built) return;
    c.pre_grasp_opening_m = fit.pre;
    c.pre_grasp_opening_px = fit.pre_px;
    c.closing_depth_m = fit.free;
    c.clearance_passed = c.closing_depth_m >= config.min_closing_depth_m;
}

// Without a camera: rectangles in pixels along the closing line, depths against the contacts'.
void check_in_pixels(Candidate& c, const DepthView& depth, const Config& config) {
    c.pre_grasp_opening_m.reset();
    const double pre = std::min(c.width_px + 2.0 * config.clearance_margin_px, config.max_opening_px);
    c.pre_grasp_opening_px = pre;
    Eigen::Vector2d closing = (c.p2 - c.p1).cast<double>();
    closing = closing.norm() > 0.0 ? Eigen::Vector2d(closing.normalized())
                                   : Eigen::Vector2d(std::sin(c.angle), -std::cos(c.angle));
    const Eigen::Vector2d across(-closing.y(), closing.x());
    const double z_contacts = (depth.at(c.p1.y(), c.p1.x()) + depth.at(c.p2.y(), c.p2.x())) / 2.0;
    const double half = pre / 2.0, d = config.finger_depth_m;
    double free = d;
    for (const double side : {-1.0, 1.0}) {
        Polygon corners;
        for (const double x : {half, half + config.finger_thickness_px}) {
            for (const double y : {-config.finger_pad_width_px / 2.0, config.finger_pad_width_px / 2.0}) {
                corners.add(c.center + side * x * closing + y * across);
            }
        }
        for_each_pixel_in(convex_hull(corners), depth.rows, depth.cols, [&](int u, int v) {
            const double z = depth.at(v, u);
            if (valid_depth(z) && z - z_contacts < free) free = z - z_contacts;
            return free > 0.0;
        });
    }
    c.closing_depth_m = std::max(0.0, free);
    c.clearance_passed = c.closing_depth_m >= config.min_closing_depth_m;
}

}  // namespace

void check_clearance(Candidate& candidate, const DepthView& depth, const std::optional<Camera>& camera,
                     const Config& config, const std::optional<Eigen::Vector3d>& down) {
    if (camera) {
        check_with_camera(candidate, depth, *camera, config, down);
    } else {
        check_in_pixels(candidate, depth, config);
    }
}

int drop_blocked(std::vector<Candidate>& candidates, const DepthView& depth, const std::optional<Camera>& camera,
                 const Config& config, const std::optional<Eigen::Vector3d>& down) {
    for (Candidate& c : candidates) check_clearance(c, depth, camera, config, down);
    const auto before = candidates.size();
    candidates.erase(
        std::remove_if(candidates.begin(), candidates.end(), [](const Candidate& c) { return !c.clearance_passed; }),
        candidates.end());
    return static_cast<int>(before - candidates.size());
}

}  // namespace graspfind
