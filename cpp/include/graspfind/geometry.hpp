// Camera geometry on the depth image: 3-D points, surface normals, and the image direction of
// a closing line that is perpendicular in 3-D to an edge (what a tilted view needs).
#pragma once

#include "graspfind/types.hpp"

#include <Eigen/Core>

#include <optional>
#include <string>

namespace graspfind {

//! The camera-frame point seen at pixel (u, v), if inside the image with a valid depth.
std::optional<Eigen::Vector3d> point_at(const DepthView& depth, const Camera& camera, int u, int v);

// Unit normal of the surface at (u, v), from the points `reach` pixels away on either side, or
// none where any of them is missing. Its sign is arbitrary.
std::optional<Eigen::Vector3d> surface_normal(const DepthView& depth, const Camera& camera, int u, int v,
                                              int reach = 2);

// Unit normal of the plane fitted (in 3-D, least squares) to the surface between two contacts:
// the readings on a grid over the square whose middle line is the segment p1-p2, less an inset at
// each end, with the readings far from the plane trimmed twice. Hundreds of readings, not four:
// on a sensor's noisy depth, differences 2 px apart tilt a normal by tens of degrees. None where
// fewer than a dozen readings remain. Its sign is arbitrary.
std::optional<Eigen::Vector3d> normal_between(const DepthView& depth, const Camera& camera, const Eigen::Vector2d& p1,
                                              const Eigen::Vector2d& p2);

//! Where the ray through `pixel` meets the plane (normal, a point on it), if in front of the camera.
std::optional<Eigen::Vector3d> ray_plane(const Camera& camera, const Eigen::Vector2d& pixel,
                                         const Eigen::Vector3d& plane_normal, const Eigen::Vector3d& plane_point);

//! The pixel (u, v) at which the camera sees camera-frame point p (p.z() > 0).
inline Eigen::Vector2d project(const Camera& camera, const Eigen::Vector3d& p) {
    return {camera.fx * p.x() / p.z() + camera.cx, camera.fy * p.y() / p.z() + camera.cy};
}

// Under perspective, the image normal of an edge is not the image of its 3-D normal: on a
// tilted view a square's opposite sides are not parallel on screen. Given an edge pixel p1, its
// image tangent and the plane of the surface beside it (normal, a point on it), this returns the
// unit image direction from p1 of the line that runs in that plane perpendicular to the edge,
// oriented along `inward`, or none when the plane is seen edge-on.
std::optional<Eigen::Vector2d> perpendicular_in_plane(const Camera& camera, const Eigen::Vector2d& p1,
                                                      const Eigen::Vector2d& tangent, const Eigen::Vector2d& inward,
                                                      const Eigen::Vector3d& plane_normal,
                                                      const Eigen::Vector3d& plane_point);
//! The same from ray_plane's points for p1 and p1 + tangent, where the caller has them already.
std::optional<Eigen::Vector2d> perpendicular_in_plane(const Camera& camera, const Eigen::Vector2d& p1,
                                                      const std::optional<Eigen::Vector3d>& at_p1,
                                                      const std::optional<Eigen::Vector3d>& at_along,
                                                      const Eigen::Vector2d& inward,
                                                      const Eigen::Vector3d& plane_normal);

// ---- poses ------------------------------------------------------------------------------------

// The unit quaternion (x, y, z, w), ROS's and pybullet's order, of a rotation matrix, with w >= 0.
// Eigen's matrix constructor divides by the largest of |w|, |x|, |y|, |z| (Shepperd's method), so
// it stays exact where w -> 0, at half turns such as a top-down grasp seen from a camera looking
// down; taking each component as sqrt(1 +- ...) with copysign of the off-diagonals is not (the
// signs come from rounding there).
Eigen::Vector4d quaternion_xyzw(const Eigen::Matrix3d& rotation);

// Throws std::invalid_argument starting with `name` unless pose is a rigid transform: finite,
// bottom row (0, 0, 0, 1), its rotation orthonormal within 1e-5 and of determinant +1.
void check_rigid(const Eigen::Matrix4d& pose, const std::string& name);

// The 4x4 pose of position p and unit quaternion q = (x, y, z, w). A quaternion whose norm is
// not 1 within 1e-3 is an error naming `name` (it is normalised otherwise).
Eigen::Matrix4d pose_from_position_quaternion(const Eigen::Vector3d& position, const Eigen::Vector4d& q_xyzw,
                                              const std::string& name);

}  // namespace graspfind
