#include "graspfind/search.hpp"

#include "graspfind/depth.hpp"
#include "graspfind/geometry.hpp"

#include "cpu.hpp"
#include "normals.hpp"
#include "on_object.hpp"
#include "walk.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

// About 620 lines, one unit on purpose: PairSearch's steps (the contact, the walk, the partner,
// the surface tests) share the frame's state (normals, plane, limits, counts) and run per edge
// pixel on the hot path; split over files they would pass that state through every call. The
// normals, the walk and the object regions, which stand alone, have their own units.
namespace graspfind {
namespace {

struct Limits {
    double max_px;
    double min_px;
    double contact_px;
};

Limits limits_at(double z, const std::optional<Camera>& camera, const Config& config, double diagonal_px) {
    Limits l{config.max_opening_px, config.min_width_px, config.contact_length_px};
    if (camera) {
        const double px_per_m = camera->fx / z;
        l = {config.max_opening_m * px_per_m, config.min_width_m * px_per_m, config.contact_length_m * px_per_m};
    }
    // No walk leaves the image: a tiny depth must not make a length overflow an int.
    l.max_px = std::min(l.max_px, diagonal_px);
    l.min_px = std::min(l.min_px, diagonal_px);
    l.contact_px = std::min(l.contact_px, diagonal_px);
    return l;
}

// The plane of the surface beside an edge, in the camera frame.
struct Plane {
    Eigen::Vector3d normal, point;
    // Where the rays through p1 and p1 + tangent1 meet it: the walk's direction and the partner's
    // edge and closing line all start from these.
    std::optional<Eigen::Vector3d> at_p1, at_along;
};

// An edge pixel p1 = (r, c) at depth z where a pair may start: its outward normal and the edge's
// image tangent there.
struct Contact {
    int r = 0, c = 0;
    ImageNormal normal;
    double z = 0.0;
    Eigen::Vector2d tangent;
};

//! The unit direction from 3-D point a to b, where both exist and differ.
std::optional<Eigen::Vector3d> direction_between(const std::optional<Eigen::Vector3d>& a,
                                                 const std::optional<Eigen::Vector3d>& b) {
    if (!a || !b) return std::nullopt;
    const Eigen::Vector3d d = *b - *a;
    const double length = d.norm();  // d / length is d.normalized(), to the bit, with one root
    if (!(length > 0.0)) return std::nullopt;
    return Eigen::Vector3d(d / length);
}

// One run of the search over a frame: the inputs, the constants derived from them, and the
// tests a pair must pass, each a method; from_edge() walks from one edge pixel.
class PairSearch {
public:
    PairSearch(const DepthView& depth, const std::vector<int>& edges, GradientTiles& gradient, ObjectRegions& objects,
               const std::optional<Camera>& camera, const Config& config, const SupportPlane& support,
               SearchCounts* counts, int blend_px)
        : depth_(depth),
          edges_(edges),
          gradient_(gradient),
          objects_(objects),
          camera_(camera),
          config_(config),
          rows_(depth.rows),
          cols_(depth.cols),
          cone_angle_(std::atan(config.friction_coef)),
          cone_sine_(std::sin(cone_angle_)),
          diagonal_px_(std::hypot(depth.rows, depth.cols)),
          min_cos_to_support_(std::cos(config.max_surface_slope)),
          normals_(depth, gradient, camera, config),
          counts_(counts),
          blend_px_(blend_px) {
        // find_edges' list as one bit a pixel, for edge_within_one.
        edge_bits_.assign((static_cast<std::size_t>(rows_) * static_cast<std::size_t>(cols_) + 63) / 64 + 1, 0);
        const long long pixels = static_cast<long long>(rows_) * cols_;
        for (const int edge : edges) {
            if (edge < 0 || edge >= pixels) {
                throw std::invalid_argument("edges: pixel index " + std::to_string(edge) + " is outside the " +
                                            std::to_string(rows_) + " x " + std::to_string(cols_) + " image");
            }
            const auto i = static_cast<std::size_t>(edge);
            edge_bits_[i / 64] |= std::uint64_t{1} << (i % 64);
        }
        // The supporting plane in the camera frame: support_normal_ . X = support_offset_.
        if (const auto plane = camera ? support.in_camera(*camera) : std::nullopt) {
            support_normal_ = plane->normal;
            support_offset_ = plane->offset;
        }
    }

    std::vector<Candidate> run() const {
        std::vector<Candidate> out;
        // find_edges' list is in raster order: a division only where the row changes.
        int r = 0, row_start = 0;
        for (const int edge : edges_) {
            if (edge < row_start || edge - row_start >= cols_) {
                r = edge / cols_;
                row_start = r * cols_;
            }
            if (auto cand = from_edge(r, edge - row_start)) out.push_back(*cand);
        }
        if (counts_) {
            counts_->edge_pixels += static_cast<long long>(edges_.size());
            counts_->candidates += static_cast<long long>(out.size());
        }
        number_objects(out, objects_);
        return out;
    }

private:
    // Whether the 3 x 3 window at the interior pixel (r, c) holds an edge pixel, one whose
    // gradient magnitude is at least the threshold: one of find_edges' list.
    bool edge_within_one(int r, int c) const {
        std::uint64_t any = 0;  // the three bits of each row, or-ed without a branch a bit
        for (int y = r - 1; y <= r + 1; ++y) {
            const auto first = static_cast<std::size_t>(y * cols_ + c - 1);
            const std::size_t word = first / 64, shift = first % 64;
            // Bits first..first + 2 may run into the next word (the bitmap has one spare at its end).
            const std::uint64_t low = edge_bits_[word] >> shift;
            const std::uint64_t high = shift > 61 ? edge_bits_[word + 1] << (64 - shift) : 0;
            any |= (low | high) & 7u;
        }
        return any != 0;
    }

    // With a camera, the checks run in the plane of the surface beside p1 (through its normal a
    // few pixels inward): under perspective the image of a square is no square, and the report's
    // image-angle tests would reject the far side of every tilted box. Without a camera, or
    // where that plane is not found, they run in the image, as in the report.
    std::optional<Plane> surface_beside(const Contact& p1) const {
        if (!camera_) return std::nullopt;
        constexpr double kInsetPx = 4.0;
        const int au = pixel_at(p1.c, -p1.normal.u * kInsetPx);
        const int av = pixel_at(p1.r, -p1.normal.v * kInsetPx);
        const auto normal = surface_normal(depth_, *camera_, au, av);
        const auto point = point_at(depth_, *camera_, au, av);
        if (!normal || !point) return std::nullopt;
        const Eigen::Vector2d at(p1.c, p1.r);
        return Plane{*normal, *point, ray_plane(*camera_, at, *normal, *point),
                     ray_plane(*camera_, at + p1.tangent, *normal, *point)};
    }

    //! The unit direction from pixel a to pixel b, in the plane or in the image.
    std::optional<Eigen::Vector3d> direction(const std::optional<Plane>& plane, const Eigen::Vector2d& a,
                                             const Eigen::Vector2d& b) const {
        if (!plane) return Eigen::Vector3d(b.x() - a.x(), b.y() - a.y(), 0.0).normalized();
        return direction_between(ray_plane(*camera_, a, plane->normal, plane->point),
                                 ray_plane(*camera_, b, plane->normal, plane->point));
    }

    // The pair that starts at edge pixel (r, c), if any.
    std::optional<Candidate> from_edge(int r, int c) const {
        const double z1 = depth_.at(r, c);
        // The checks before the walk only reject, so the cheapest run first.
        if (!normals_.may_be_near_side(r, c, z1)) return rejected(&SearchCounts::far_side);
        gradient_.require(r, r, c, c);
        const auto n1 = normals_.normal_at(r, c, gradient_.planes().gx(r, c), gradient_.planes().gy(r, c));
        if (!n1) return rejected(&SearchCounts::no_normal);
        if (!normals_.on_near_side(r, c, *n1, z1)) return rejected(&SearchCounts::far_side);
        if (!on_an_object(r, c, *n1)) return rejected(&SearchCounts::off_object);
        const Limits limits = limits_at(z1, camera_, config_, diagonal_px_);
        const auto agrees = [&](int y, int x) { return normals_.agrees_at_step(y, x, *n1); };
        if (!normals_.on_stable_patch(r, c, *n1, limits.contact_px / 2, agrees)) {
            return rejected(&SearchCounts::corner);
        }
        // Walk inward, one pixel of the dominant axis per step (no pixel twice): against the
        // image normal, or with a camera along the surface's 3-D perpendicular to the edge.
        const Contact p1{r, c, *n1, z1, Eigen::Vector2d(-n1->v, n1->u)};
        // A contour pixel that gives no pair across the body is still tried as the edge of a flat
        // top (a vertical face's edge passes on_contour too), and counted by that test alone.
        // On a sensor's frame the contour is read where the surface starts, past a blended band
        // (surface_start): a blended pixel's chord to the top runs along the view at any step,
        // a box's edge too.
        const double dominant_in = std::max(std::abs(n1->u), std::abs(n1->v));
        const Contact contour_at = surface_start(p1, -n1->u / dominant_in, -n1->v / dominant_in).first;
        if (const auto level = on_contour(contour_at)) {
            if (auto cand = across_curved_body(contour_at, *level, limits)) return cand;
        }
        const Eigen::Vector2d at(c, r), inward(-n1->u, -n1->v);
        const std::optional<Plane> plane = surface_beside(p1);
        if (plane && support_normal_ && std::abs(plane->normal.dot(*support_normal_)) < min_cos_to_support_ &&
            !side_graspable(*plane)) {
            return rejected(&SearchCounts::steep_surface);
        }
        Eigen::Vector2d walk = inward;
        if (plane) {
            if (const auto d =
                    perpendicular_in_plane(*camera_, at, plane->at_p1, plane->at_along, inward, plane->normal)) {
                walk = *d;
            }
        }
        const double dominant = std::max(std::abs(walk.x()), std::abs(walk.y()));
        const double su = walk.x() / dominant, sv = walk.y() / dominant;
        const double step_px = 1.0 / dominant;
        const auto [start, skipped] = surface_start(p1, su, sv);
        const Walk w{start.r, start.c,
                     su,      sv,
                     step_px, static_cast<int>(limits.max_px / step_px) - skipped,
                     start.z, config_.flatness_tolerance_m};
        Fall fell;
        const WalkEnd end = walk_until_fall(depth_, w, fell);
        if (end != WalkEnd::fell) return rejected(walk_rejection(end));
        return partner(start, limits, plane, w, fell);
    }

    // Whether the contact at edge pixel (r, c) lies on an object region (objects.hpp): p1 itself,
    // or where a sensor blended the step, the pixel blend_px + 1 inward of it. A step whose near
    // side is the support (a table's far end against the background, seen from a camera 50-70
    // degrees off vertical) gives no grasp; without this its edge pixels were dropped only at the
    // midpoint, after a walk of up to the opening each (half of a fixed50 frame's time).
    bool on_an_object(int r, int c, const ImageNormal& n) const {
        if (objects_.at(r, c) != 0) return true;
        if (blend_px_ == 0) return false;
        const int u = pixel_at(c, -n.u * (blend_px_ + 1)), v = pixel_at(r, -n.v * (blend_px_ + 1));
        return u >= 0 && v >= 0 && u < cols_ && v < rows_ && objects_.at(v, u) != 0;
    }

    // Real sensors blend the two surfaces of a step over a pixel or two (stereo windows, edge
    // filters, flying pixels): where the edge pixel, and then the next, lies farther than the
    // pixel inward of it by more than the tolerance, it is not yet the surface, and the contact
    // and the walk start on the first pixel that is (up to blend_px of them: none on a rendered
    // frame, conditioning.hpp's blend_px_for). Returns that
    // contact (p1's normal and tangent) and how many steps of (su, sv) in from p1 it lies.
    std::pair<Contact, int> surface_start(const Contact& p1, double su, double sv) const {
        Contact start = p1;
        int steps = 0;
        for (int k = 1; k <= blend_px_; ++k) {
            const int u = pixel_at(p1.c, su * k), v = pixel_at(p1.r, sv * k);
            if (u < 1 || v < 1 || u + 1 >= cols_ || v + 1 >= rows_) break;
            const double z = depth_.at(v, u);
            if (!valid_depth(z) || !(start.z - z > config_.flatness_tolerance_m)) break;
            start.r = v;
            start.c = u;
            start.z = z;
            steps = k;
        }
        return {start, steps};
    }

    // The walk `w` from p1 fell away at (fell.u, fell.v) on step fell.k: (fell.last_u,
    // fell.last_v) is the partner p2, if the normal there is opposite to p1's and both contacts
    // pass the physics.
    std::optional<Candidate> partner(const Contact& p1, const Limits& limits, const std::optional<Plane>& plane,
                                     const Walk& w, const Fall& fell, bool creases = true) const {
        const int r = p1.r, c = p1.c, u = fell.u, v = fell.v, last_u = fell.last_u, last_v = fell.last_v;
        // At a step edge the normal is read where the depth changes, at (u, v), expecting it
        // opposite to p1's; a diagonal walk can step over the edge's one-pixel outer band, so
        // look around (u, v) for it. At a crease (no step edge there) it is read one pixel
        // further, on the side face, from the planes' inverse-depth difference.
        const bool crease = creases && plane && !edge_within_one(v, u);
        const int cu = pixel_at(c, w.su * (fell.k + 1));
        const int cv = pixel_at(r, w.sv * (fell.k + 1));
        if (crease && (cu < 1 || cv < 1 || cu + 1 >= cols_ || cv + 1 >= rows_)) return rejected(&SearchCounts::border);
        const auto n2 = crease ? normals_.crease_normal(plane->normal, plane->point, cv, cu)
                               : normals_.normal_at(v, u, -p1.normal.u, p1.normal.v);
        if (!n2 || n2->u * p1.normal.u + n2->v * p1.normal.v >= 0.0) return rejected(&SearchCounts::no_opposite);
        const double du = last_u - c, dv = last_v - r;
        const double width = std::hypot(du, dv);
        if (width < limits.min_px || width > limits.max_px || width <= 0.0) return rejected(&SearchCounts::width);
        // Antipodal: the two edges parallel within antipodal_tolerance. Friction: the closing
        // line within the cone around each contact normal, i.e. at most sin(cone) along either edge.
        const Eigen::Vector2d at1(c, r), q(u, v), p2(last_u, last_v);
        const auto edge1 =
            plane ? direction_between(plane->at_p1, plane->at_along) : direction(plane, at1, at1 + p1.tangent);
        const auto edge2 = direction(plane, q, q + Eigen::Vector2d(-n2->v, n2->u));
        const auto closing = plane
                                 ? direction_between(plane->at_p1, ray_plane(*camera_, p2, plane->normal, plane->point))
                                 : direction(plane, at1, p2);
        if (!edge1 || !edge2 || !closing) return rejected(&SearchCounts::antipodal);
        // acos(min(1, |dot|)) > tolerance, as beyond_antipodal_tolerance decides it.
        if (normals_.beyond_antipodal_tolerance(std::abs(edge1->dot(*edge2)))) {
            return rejected(&SearchCounts::antipodal);
        }
        if (std::abs(closing->dot(*edge1)) > cone_sine_ || std::abs(closing->dot(*edge2)) > cone_sine_) {
            return rejected(&SearchCounts::friction);
        }
        const auto agrees = [&](int y, int x) {
            if (!crease) return normals_.agrees_at_step(y, x, *n2);
            const auto m = normals_.crease_normal(plane->normal, plane->point, y, x);
            return m && !normals_.outside_friction_cone(m->u * n2->u + m->v * n2->v);
        };
        if (!normals_.on_stable_patch(crease ? cv : v, crease ? cu : u, *n2, limits.contact_px / 2, agrees)) {
            return rejected(&SearchCounts::partner_corner);
        }

        Candidate cand;
        cand.p1 = {c, r};
        cand.p2 = {last_u, last_v};
        cand.center = {(c + last_u) / 2.0, (r + last_v) / 2.0};
        cand.width_px = width;
        cand.angle = grasp_angle(du, dv);
        if (!place_on_object(cand, objects_, depth_, (p1.z + depth_.at(last_v, last_u)) / 2.0)) {
            return rejected(&SearchCounts::off_object);
        }
        if (is_fixture(cand)) return rejected(&SearchCounts::fixture);
        return cand;
    }

    // Where p1 lies on a curved body's occluding contour (a lying cylinder, a bottle, a mug's
    // body, a toy, seen from above), the surface there runs along the view ray and its normal
    // lies across the approach: the contact a pad closing level with the table needs, and one
    // the flat test (the surface beside p1 within max_surface_slope of the table) rejects. The
    // pair is then tested in the level plane through p1 (the supporting plane's normal, found
    // with a camera): a walk over the body's crest to the first pixel beyond its far contour
    // (walk_over_crest), the partner's tests as on a flat top, and at both contacts the surface's
    // slope against the closing line (along_view_at_contour). A top face's edge is no contour (the
    // surface runs along the closing line there), nor is a plane seen at an angle.
    struct Level {
        Plane plane;
        Eigen::Vector2d walk;  //!< the image direction square to the edge in the level plane
        bool contour_seen;     //!< the chords at p1 ran along the view (else round_section decides)
    };
    std::optional<Level> on_contour(const Contact& p1) const {
        if (!camera_ || !support_normal_) return std::nullopt;
        const auto x1 = point_at(depth_, *camera_, p1.c, p1.r);
        if (!x1) return std::nullopt;
        const Eigen::Vector2d at(p1.c, p1.r), inward(-p1.normal.u, -p1.normal.v);
        Level level{Plane{*support_normal_, *x1, ray_plane(*camera_, at, *support_normal_, *x1),
                          ray_plane(*camera_, at + p1.tangent, *support_normal_, *x1)},
                    inward, false};
        if (const auto d = perpendicular_in_plane(*camera_, at, level.plane.at_p1, level.plane.at_along, inward,
                                                  level.plane.normal)) {
            level.walk = *d;
        }
        const auto ahead = ray_plane(*camera_, at + level.walk, *support_normal_, *x1);
        if (!ahead) return std::nullopt;
        level.contour_seen = along_view_at_contour(at, level.walk, *x1, *ahead);
        // A sensor blurs the chords at a contour (round_section): its pixel is tried across the body.
        if (!level.contour_seen && blend_px_ == 0) return std::nullopt;
        return level;
    }

    // Its rejections are not counted: the flat test that follows counts the pixel.
    std::optional<Candidate> across_curved_body(const Contact& p1, const Level& level, const Limits& limits) const {
        const QuietCounts quiet(quiet_);
        const Eigen::Vector2d walk = level.walk;
        const double dominant = std::max(std::abs(walk.x()), std::abs(walk.y()));
        const Walk w{p1.r,
                     p1.c,
                     walk.x() / dominant,
                     walk.y() / dominant,
                     1.0 / dominant,
                     static_cast<int>(limits.max_px * dominant),
                     p1.z,
                     config_.flatness_tolerance_m};
        // A contour the chords did not show (a sensor's) is tried only on a body that rises by the
        // tolerance within the blend and a small body's rise: a circle of radius R rises by t within
        // t^2 / 2R of its contour, and R is at least half min_width. A face seen square (a box's
        // top from above) never rises: the walk leaves it there, not at its far edge.
        int rise_within = w.max_steps + 1;
        if (!level.contour_seen) {
            const double tolerance_px = config_.flatness_tolerance_m * camera_->fx / p1.z;
            const double steps = 2 * blend_px_ + std::ceil(tolerance_px * tolerance_px / limits.min_px * dominant);
            // Clamped before the cast: a min_width of 0 makes it infinite.
            if (steps < rise_within) rise_within = static_cast<int>(steps);
        }
        Fall fell;
        const WalkEnd end = walk_over_crest(w, rise_within, fell);
        if (end != WalkEnd::fell) return rejected(walk_rejection(end));
        const Eigen::Vector3d& x1 = level.plane.point;
        const auto x2 = point_at(depth_, *camera_, fell.last_u, fell.last_v);
        if (!x2) return rejected(&SearchCounts::partner_corner);
        const bool contours_seen = level.contour_seen &&
                                   along_view_at_contour(Eigen::Vector2d(p1.c, p1.r), walk, x1, *x2) &&
                                   along_view_at_contour(Eigen::Vector2d(fell.last_u, fell.last_v), -walk, *x2, x1);
        if (!contours_seen && !(blend_px_ > 0 && round_section(p1, limits, w, fell, x1, *x2))) {
            return rejected(&SearchCounts::partner_corner);
        }
        return partner(p1, limits, level.plane, w, fell, false);
    }

    // A sensor's depth at an occluding contour is what its matching window makes of the body and
    // of what lies beyond: over the last pixels the body's fall to its contour is cut short (a
    // RealSense's 80 mm mug at 0.48 m falls 0.2-1.4 mm a pixel there, where its circle falls 7 mm
    // in the first), so the chords that along_view_at_contour reads lie along the closing line,
    // as on a face seen square. The body's section still shows its contour. The walk's points,
    // in the plane square to the contour's 3-D direction (read a pad's half-length along the edge,
    // inside the blend), must lie on a circle: within a quarter of the flatness tolerance, past
    // the blend at either end, with its centre beyond the contacts from the camera (a convex
    // body, not a bowl's inside). And where the ray through each contact pixel meets that circle
    // (or passes it within the flatness tolerance), its normal must lie within the friction cone
    // of the closing line, as along_view_at_contour asks of the chords. A box seen across a
    // corner (two planes) or a face seen at an angle fits no such circle.
    bool round_section(const Contact& p1, const Limits& limits, const Walk& w, const Fall& fell,
                       const Eigen::Vector3d& x1, const Eigen::Vector3d& x2) const {
        const int trim = 2 * blend_px_;
        const int last = fell.k - 1;  // the walk's pixels 0..last lie on the body
        if (last - 2 * trim < kRoundSectionPoints) return false;
        // First, and cheaply, no plane and no hollow: over a plane the inverse depth is affine in
        // the pixel, so its second difference at the walk's quarter points is nought, where a
        // convex circle's depth there comes nearer by a quarter of its radius (a bowl's goes farther).
        const auto inverse_depth = [&](int k) { return 1.0 / depth_.at(w.v_at(k), w.u_at(k)); };
        const int quarter = last / 4;
        const double bend = inverse_depth(quarter) - 2.0 * inverse_depth(2 * quarter) + inverse_depth(3 * quarter);
        if (!(-bend * p1.z * p1.z > config_.flatness_tolerance_m / 4.0)) return false;
        const double half = limits.contact_px / 2;
        const auto inside_along = [&](double s) {
            return point_at(depth_, *camera_, round_to_int(p1.c - p1.normal.u * trim + p1.tangent.x() * s),
                            round_to_int(p1.r - p1.normal.v * trim + p1.tangent.y() * s));
        };
        const auto axis = direction_between(inside_along(-half), inside_along(half));
        if (!axis) return false;
        Eigen::Vector3d e1 = x2 - x1;
        e1 -= e1.dot(*axis) * *axis;
        if (!(e1.norm() > 0.0)) return false;
        e1.normalize();
        const Eigen::Vector3d e2 = axis->cross(e1);
        const auto in_section = [&](const Eigen::Vector3d& x) {
            const Eigen::Vector3d d = x - x1;
            return Eigen::Vector2d(d.dot(e1), d.dot(e2));
        };
        // Kasa's algebraic circle fit, x^2 + y^2 + D x + E y + F = 0 in least squares: one 3 x 3
        // solve over the points, where a geometric fit would iterate. The walk's pixels are on
        // valid depth (walk_over_crest), so each has its point.
        section_.clear();
        Eigen::Matrix3d normal_matrix = Eigen::Matrix3d::Zero();
        Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
        for (int k = trim; k <= last - trim; ++k) {
            const Eigen::Vector2d q = in_section(*point_at(depth_, *camera_, w.u_at(k), w.v_at(k)));
            const Eigen::Vector3d row(q.x(), q.y(), 1.0);
            normal_matrix += row * row.transpose();
            rhs -= row * q.squaredNorm();
            section_.push_back(q);
        }
        const Eigen::Vector3d def = normal_matrix.ldlt().solve(rhs);
        const Eigen::Vector2d centre(-def.x() / 2.0, -def.y() / 2.0);
        const double radius_squared = centre.squaredNorm() - def.z();
        if (!std::isfinite(radius_squared) || !(radius_squared > 0.0)) return false;
        const double radius = std::sqrt(radius_squared);
        double residual = 0.0;
        for (const Eigen::Vector2d& q : section_) residual += std::pow((q - centre).norm() - radius, 2);
        const double tolerance = config_.flatness_tolerance_m;
        if (!(std::sqrt(residual / static_cast<double>(section_.size())) <= tolerance / 4.0)) return false;
        // Each contact's ray, in the section: where it meets the circle (or, missing it by at most
        // the tolerance, passes nearest), the normal must lie within the friction cone of the
        // closing line, outward: -e1 at x1, e1 at x2.
        const double cos_cone = std::cos(cone_angle_);
        const auto holds = [&](const Eigen::Vector3d& x, double outward) {
            const Eigen::Vector2d q = in_section(x);
            Eigen::Vector2d ray(x.dot(e1), x.dot(e2));  // x is on its ray from the camera
            if (!(ray.norm() > 0.0)) return false;
            ray.normalize();
            const Eigen::Vector2d from_centre = q - centre;
            const double b = ray.dot(from_centre);
            if (!(b < 0.0)) return false;  // the centre lies beyond the contact: a convex body
            const double discriminant = b * b - (from_centre.squaredNorm() - radius_squared);
            double t = -b;  // the ray's point nearest the centre
            if (discriminant >= 0.0) {
                t = -b - std::sqrt(discriminant);  // where the ray enters the circle
            } else if (std::sqrt(radius_squared - discriminant) > radius + tolerance) {
                return false;  // sqrt(|q - centre|^2 - b^2): the ray's distance from the centre
            }
            const Eigen::Vector2d normal = (q + t * ray - centre).normalized();
            return outward * normal.x() >= cos_cone;
        };
        return holds(x1, -1.0) && holds(x2, 1.0);
    }
    static constexpr int kRoundSectionPoints = 6;  // fewer past the blend fit any circle

    // Over a convex body seen from outside, the depth along a line across it comes nearer up to
    // the crest and goes farther after it: the walk from the contour pixel (w.r, w.c) fails
    // (in_front) where the depth after the crest comes nearer again by more than the tolerance (a
    // second body, or something on top), and falls at the first pixel farther than the start by
    // more than the tolerance and than the pixel before it: beyond the far contour. The body must
    // rise by more than the tolerance above its contour, or it is no curved body (in_front too).
    // By step rise_within the body must have risen so.
    WalkEnd walk_over_crest(const Walk& w, int rise_within, Fall& fell) const {
        double nearest = w.z1, farthest_after_crest = 0.0, previous = w.z1;
        bool past_crest = false;
        int last_u = w.c, last_v = w.r;
        for (int k = 1; k <= w.max_steps + 1; ++k) {
            const int u = w.u_at(k), v = w.v_at(k);
            if (u < 1 || v < 1 || u + 1 >= cols_ || v + 1 >= rows_) return WalkEnd::border;
            const double z = depth_.at(v, u);
            if (!valid_depth(z)) return WalkEnd::hole;
            if (z - w.z1 > w.tolerance_m && z - previous > w.tolerance_m) {
                if (!(w.z1 - nearest > w.tolerance_m)) return WalkEnd::in_front;
                fell = {k, u, v, last_u, last_v};
                return WalkEnd::fell;
            }
            if (k > w.max_steps) return WalkEnd::too_long;
            if (!past_crest && z - nearest > w.tolerance_m) past_crest = true;
            if (past_crest) {
                if (farthest_after_crest - z > w.tolerance_m) return WalkEnd::in_front;
                farthest_after_crest = std::max(farthest_after_crest, z);
            }
            nearest = std::min(nearest, z);
            if (k >= rise_within && !(w.z1 - nearest > w.tolerance_m)) return WalkEnd::in_front;
            previous = z;
            last_u = u;
            last_v = v;
        }
        return WalkEnd::too_long;
    }

    // Whether the surface at the contour contact x (pixel `at`) runs along the view within the
    // friction cone of the closing line to the other contact: the angle between the closing line
    // and the plane square to it, of the chord from x to the point a pixel along `inward`, or
    // (where the pixel's centre lies inside the contour) that angle extrapolated to x from the
    // next pixel's chord. Over a convex section the chords turn towards the view as they near its
    // contour, where the surface is tangent to the ray; over a plane they keep its inclination.
    bool along_view_at_contour(const Eigen::Vector2d& at, const Eigen::Vector2d& inward, const Eigen::Vector3d& x,
                               const Eigen::Vector3d& other) const {
        const int u = round_to_int(at.x()), v = round_to_int(at.y());  // a pixel's centre: whole already
        const auto y1 = point_at(depth_, *camera_, pixel_at(u, inward.x()), pixel_at(v, inward.y()));
        const auto y2 = point_at(depth_, *camera_, pixel_at(u, 2.0 * inward.x()), pixel_at(v, 2.0 * inward.y()));
        const Eigen::Vector3d closing = other - x;
        if (!y1 || !y2 || !(closing.norm() > 0.0)) return false;
        const auto inclination = [&](const Eigen::Vector3d& chord) {
            const double length = chord.norm() * closing.norm();
            return length > 0.0 ? std::asin(std::min(1.0, std::abs(chord.dot(closing)) / length)) : M_PI / 2;
        };
        const double outer = inclination(*y1 - x), inner = inclination(*y2 - *y1);
        return std::min(outer, 2.0 * outer - inner) <= cone_angle_;
    }

    // Whether the candidate's object is a container's wall or rim (ObjectRegions), or larger
    // across than max_object_size (metres at the candidate's depth, with a camera): a bin's walls
    // or a shelf, which no grasp lifts.
    bool is_fixture(const Candidate& cand) const {
        return objects_.fixture(cand.object_id) || objects_.larger_than_an_object(cand.object_id, cand.depth);
    }

    // A surface steeper than max_surface_slope (a side, not a top) is grasped across only where
    // the camera looks along the approach, within 45 degrees of the surface's normal, so the free
    // space the gripper comes in through is what it sees, and from more than 45 degrees off the
    // table's normal, a low camera that sees a tall object's body and its top barely; and the
    // contact stands at least half a pad's width (finger_pad_width_m / 2) above the supporting
    // plane, so the pads, closing along the side, clear the table. A wrist camera looking down
    // (even tilted 30 degrees) grasps tops, not the side faces it sees at a grazing angle.
    bool side_graspable(const Plane& plane) const {
        if (!plane.at_p1) return false;
        const Eigen::Vector3d ray = plane.at_p1->normalized();
        if (std::abs(plane.normal.dot(ray)) < kCosSideGraspView) return false;
        if (std::abs(support_normal_->dot(ray)) > kCosSideGraspView) return false;  // a view from above
        const double height = std::abs(support_normal_->dot(*plane.at_p1) - support_offset_);
        return height >= config_.finger_pad_width_m / 2.0;
    }
    static constexpr double kCosSideGraspView = 0.70710678118654752;  // cos(45 degrees)

    //! No candidate, counted under `reason` when counting.
    std::nullopt_t rejected(long long SearchCounts::*reason) const {
        if (counts_ && !quiet_) ++(counts_->*reason);
        return std::nullopt;
    }

    static long long SearchCounts::*walk_rejection(WalkEnd end) {
        switch (end) {
            case WalkEnd::hole:
                return &SearchCounts::hole;
            case WalkEnd::border:
                return &SearchCounts::border;
            case WalkEnd::in_front:
                return &SearchCounts::not_flat;
            default:
                return &SearchCounts::too_wide;
        }
    }

    const DepthView& depth_;
    const std::vector<int>& edges_;
    GradientTiles& gradient_;  // filled as read: the search reads it only near edges
    ObjectRegions& objects_;   // flooded as asked: the search asks only at candidates' midpoints
    const std::optional<Camera>& camera_;
    const Config& config_;
    const int rows_, cols_;
    const double cone_angle_;
    const double cone_sine_;
    const double diagonal_px_;
    const double min_cos_to_support_;
    const EdgeNormals normals_;
    std::optional<Eigen::Vector3d> support_normal_;
    double support_offset_ = 0.0;
    std::vector<std::uint64_t> edge_bits_;          // bit r * cols + c: (r, c) is an edge pixel
    SearchCounts* counts_;                          // where given, why each edge pixel gave no candidate
    mutable bool quiet_ = false;                    // rejections not counted (a first try of the pixel)
    mutable std::vector<Eigen::Vector2d> section_;  // round_section's points, kept for the frame
    // Sets a flag for its lifetime (one run of the search is one thread's).
    struct QuietCounts {
        explicit QuietCounts(bool& flag) : flag_(flag) { flag_ = true; }
        ~QuietCounts() { flag_ = false; }
        QuietCounts(const QuietCounts&) = delete;
        QuietCounts& operator=(const QuietCounts&) = delete;
        bool& flag_;
    };
    const int blend_px_;  // how many pixels at a step a sensor may have blended
};

}  // namespace

double grasp_angle(double du, double dv) {
    // y up: dy = -dv. (pi/2 - atan2(dy, dx)) lies in [-pi/2, 3pi/2]; fold it into [0, pi).
    double angle = std::fmod(M_PI / 2 - std::atan2(-dv, du), M_PI);
    if (angle < 0.0) angle += M_PI;
    if (angle >= M_PI) angle = 0.0;
    return angle;
}

std::vector<Candidate> search_pairs(const DepthView& depth, const std::vector<int>& edges, GradientTiles& gradient,
                                    ObjectRegions& objects, const std::optional<Camera>& camera, const Config& config,
                                    const SupportPlane& support, SearchCounts* counts, int blend_px) {
    return PairSearch(depth, edges, gradient, objects, camera, config, support, counts, blend_px).run();
}

}  // namespace graspfind
