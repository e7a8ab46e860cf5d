#include "graspfind/geometry.hpp"

#include "graspfind/depth.hpp"
#include "statistics.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace graspfind {

std::optional<Eigen::Vector3d> point_at(const DepthView& depth, const Camera& camera, int u, int v) {
    if (u < 0 || v < 0 || u >= depth.cols || v >= depth.rows) return std::nullopt;
    const double z = depth.at(v, u);
    if (!valid_depth(z)) return std::nullopt;
    return camera.backproject(u, v, z);
}

std::optional<Eigen::Vector3d> surface_normal(const DepthView& depth, const Camera& camera, int u, int v, int reach) {
    const auto left = point_at(depth, camera, u - reach, v), right = point_at(depth, camera, u + reach, v);
    const auto up = point_at(depth, camera, u, v - reach), down = point_at(depth, camera, u, v + reach);
    if (!left || !right || !up || !down) return std::nullopt;
    const Eigen::Vector3d n = (*right - *left).cross(*down - *up);
    const double length = n.norm();  // n / length is n.normalized(), to the bit, with one root
    if (!(length > 0.0)) return std::nullopt;
    return Eigen::Vector3d(n / length);
}

namespace {

// The least-squares plane's unit normal through the points with keep set (their scatter's
// smallest axis), or none when fewer than kMinPlanePoints are kept or the points lie on a line.
constexpr int kMinPlanePoints = 12;

std::optional<Eigen::Vector3d> fitted_normal(const std::vector<Eigen::Vector3d>& points, const std::vector<char>& keep,
                                             Eigen::Vector3d& centroid) {
    // One pass of sums about the first point (the points span centimetres 0.5 m away: about a
    // point of their own the second moments keep their digits).
    const Eigen::Vector3d about = points.empty() ? Eigen::Vector3d::Zero() : points.front();
    int n = 0;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    Eigen::Matrix3d moments = Eigen::Matrix3d::Zero();
    for (std::size_t i = 0; i < points.size(); ++i) {
        if (!keep[i]) continue;
        const Eigen::Vector3d p = points[i] - about;
        sum += p;
        moments.selfadjointView<Eigen::Lower>().rankUpdate(p);
        ++n;
    }
    if (n < kMinPlanePoints) return std::nullopt;
    const Eigen::Vector3d mean = sum / n;
    centroid = about + mean;
    Eigen::Matrix3d scatter = moments.selfadjointView<Eigen::Lower>();
    scatter -= n * mean * mean.transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver;
    solver.computeDirect(scatter);  // closed form for 3 x 3: a fraction of the iterative solver's time
    const Eigen::Vector3d values = solver.eigenvalues();  // ascending
    if (!(values(1) > 0.0)) return std::nullopt;          // collinear: no plane
    return Eigen::Vector3d(solver.eigenvectors().col(0).normalized());
}

}  // namespace

std::optional<Eigen::Vector3d> normal_between(const DepthView& depth, const Camera& camera, const Eigen::Vector2d& p1,
                                              const Eigen::Vector2d& p2) {
    const Eigen::Vector2d along = p2 - p1;
    const double length = along.norm();
    if (!(length > 0.0)) return std::nullopt;
    const Eigen::Vector2d unit = along / length, across(-unit.y(), unit.x());
    // Clear of the contacts' own pixels (the edge, a flying pixel or a hole beside it), and a
    // grid of at most 17 x 17 readings, which bounds the cost of a grasp's pose.
    const double inset = std::max(2.0, 0.15 * length), span = length - 2.0 * inset;
    if (!(span >= 2.0)) return std::nullopt;
    const int steps = std::min(16, static_cast<int>(span));
    // The reading i steps along the segment (from the inset) and `side` of the span across it.
    const auto reading = [&](int i, double side) {
        const Eigen::Vector2d pixel = p1 + unit * (inset + span * i / steps) + across * (span * side);
        return point_at(depth, camera, static_cast<int>(std::lround(pixel.x())),
                        static_cast<int>(std::lround(pixel.y())));
    };
    std::vector<Eigen::Vector3d> points;
    points.reserve(static_cast<std::size_t>((steps + 1) * (steps + 1)));
    for (int i = 0; i <= steps; ++i) {
        for (int j = 0; j <= steps; ++j) {
            if (const auto p = reading(i, j / static_cast<double>(steps) - 0.5)) points.push_back(*p);
        }
    }
    // The straddled surface, not what lies beyond it: readings within a slope of 1 in 2 (27
    // degrees; a steeper surface keeps its readings nearer the middle line) over the square's half
    // diagonal of the middle line's median depth, plus 3 robust sigmas of that line's own spread
    // (the noise).
    std::vector<double> line;
    for (int i = 0; i <= steps; ++i) {
        if (const auto p = reading(i, 0.0)) line.push_back(p->z());
    }
    if (line.size() < 3) return std::nullopt;
    const double line_z = median_of(line);
    for (double& z : line) z = std::abs(z - line_z);
    const double gate = 0.5 * std::sqrt(0.5) * span * line_z / camera.fx + 3.0 * robust_sigma(line);
    std::vector<char> keep(points.size(), 1);
    for (std::size_t i = 0; i < points.size(); ++i) keep[i] = std::abs(points[i].z() - line_z) <= gate ? 1 : 0;
    Eigen::Vector3d centroid;
    auto normal = fitted_normal(points, keep, centroid);
    // Trim what lies off the plane by more than 3 robust sigmas of the kept readings' residuals:
    // a neighbour, the table beside a narrow object, a flying pixel. A micrometre's floor keeps an
    // exact plane's readings, whose residuals are rounding.
    for (int pass = 0; pass < 2 && normal; ++pass) {
        std::vector<double> residual, kept;
        for (std::size_t i = 0; i < points.size(); ++i) {
            residual.push_back(std::abs(normal->dot(points[i] - centroid)));
            if (keep[i]) kept.push_back(residual.back());
        }
        const double limit = std::max(3.0 * robust_sigma(kept), 1e-6);
        bool trimmed = false;
        for (std::size_t i = 0; i < points.size(); ++i) {
            if (keep[i] && residual[i] > limit) keep[i] = 0, trimmed = true;
        }
        if (!trimmed) break;  // the same points: the same plane
        normal = fitted_normal(points, keep, centroid);
    }
    return normal;
}

std::optional<Eigen::Vector3d> ray_plane(const Camera& camera, const Eigen::Vector2d& pixel, const Eigen::Vector3d& n,
                                         const Eigen::Vector3d& point) {
    const Eigen::Vector3d ray((pixel.x() - camera.cx) / camera.fx, (pixel.y() - camera.cy) / camera.fy, 1.0);
    const double denom = n.dot(ray);
    if (std::abs(denom) < 1e-6 * ray.norm()) return std::nullopt;
    const double t = n.dot(point) / denom;
    if (!(t > 0.0)) return std::nullopt;
    return Eigen::Vector3d(t * ray);
}

std::optional<Eigen::Vector2d> perpendicular_in_plane(const Camera& camera, const Eigen::Vector2d& p1,
                                                      const Eigen::Vector2d& tangent, const Eigen::Vector2d& inward,
                                                      const Eigen::Vector3d& plane_normal,
                                                      const Eigen::Vector3d& plane_point) {
    return perpendicular_in_plane(camera, p1, ray_plane(camera, p1, plane_normal, plane_point),
                                  ray_plane(camera, p1 + tangent, plane_normal, plane_point), inward, plane_normal);
}

std::optional<Eigen::Vector2d> perpendicular_in_plane(const Camera& camera, const Eigen::Vector2d& p1,
                                                      const std::optional<Eigen::Vector3d>& a,
                                                      const std::optional<Eigen::Vector3d>& b,
                                                      const Eigen::Vector2d& inward,
                                                      const Eigen::Vector3d& plane_normal) {
    if (!a || !b) return std::nullopt;
    const Eigen::Vector3d along = plane_normal.cross(*b - *a);  // in the plane, perpendicular to the edge
    const double along_length = along.norm();  // v / v.norm() is v.normalized(), to the bit, with one root
    if (!(along_length > 0.0)) return std::nullopt;
    // A step of about one pixel's footprint, so the projection stays local.
    const Eigen::Vector3d ahead = *a + (along / along_length) * ((*b - *a).norm());
    if (!(ahead.z() > 0.0)) return std::nullopt;
    const Eigen::Vector2d d = project(camera, ahead) - p1;
    const double d_length = d.norm();
    if (!(d_length > 0.0)) return std::nullopt;
    const Eigen::Vector2d unit = d / d_length;
    return unit.dot(inward) >= 0.0 ? unit : Eigen::Vector2d(-unit);
}

Eigen::Vector4d quaternion_xyzw(const Eigen::Matrix3d& rotation) {
    Eigen::Quaterniond q(rotation);
    q.normalize();
    if (q.w() < 0.0) q.coeffs() = -q.coeffs();  // q and -q are one rotation: report the one with w >= 0
    return {q.x(), q.y(), q.z(), q.w()};
}

void check_rigid(const Eigen::Matrix4d& pose, const std::string& name) {
    if (!pose.allFinite()) throw std::invalid_argument(name + ": the pose has non-finite entries");
    if (pose.row(3) != Eigen::RowVector4d(0.0, 0.0, 0.0, 1.0)) {
        std::ostringstream s;
        s << name << ": not a rigid transform, the bottom row is (" << pose(3, 0) << ", " << pose(3, 1) << ", "
          << pose(3, 2) << ", " << pose(3, 3) << "), expected (0, 0, 0, 1)";
        throw std::invalid_argument(s.str());
    }
    const Eigen::Matrix3d r = pose.topLeftCorner<3, 3>();
    const double off = (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
    if (off > 1e-5) {
        std::ostringstream s;
        s << name << ": not a rigid transform, its rotation is not orthonormal (R^T R - I reaches " << off << ")";
        throw std::invalid_argument(s.str());
    }
    if (r.determinant() < 0.0) {
        throw std::invalid_argument(name + ": not a rigid transform, its rotation is a reflection (determinant -1)");
    }
}

Eigen::Matrix4d pose_from_position_quaternion(const Eigen::Vector3d& position, const Eigen::Vector4d& q_xyzw,
                                              const std::string& name) {
    const double norm = q_xyzw.norm();
    if (!position.allFinite() || !q_xyzw.allFinite() || std::abs(norm - 1.0) > 1e-3) {
        std::ostringstream s;
        s << name << ": expected a finite position and a unit quaternion (x, y, z, w), got a quaternion of norm "
          << norm;
        throw std::invalid_argument(s.str());
    }
    const Eigen::Quaterniond q(q_xyzw[3] / norm, q_xyzw[0] / norm, q_xyzw[1] / norm, q_xyzw[2] / norm);
    Eigen::Matrix4d pose = Eigen::Matrix4d::Identity();
    pose.topLeftCorner<3, 3>() = q.toRotationMatrix();
    pose.topRightCorner<3, 1>() = position;
    return pose;
}

}  // namespace graspfind
