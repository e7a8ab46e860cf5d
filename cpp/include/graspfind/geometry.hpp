// Camera geometry on the depth image: 3-D points, surface normals, and the image direction of
// a closing line that is perpendicular in 3-D to an edge (what a tilted view needs).
#pragma once

#include "graspfind/types.hpp"

#include <Eigen/Core>

#include <optional>

namespace graspfind {

//! The camera-frame point seen at pixel (u, v), if inside the image with a valid depth.
std::optional<Eigen::Vector3d> point_at(const DepthView& depth, const Camera& camera, int u, int v);

// Unit normal of the surface at (u, v), from the points `reach` pixels away on either side, or
// none where any of them is missing. Its sign is arbitrary.
std::optional<Eigen::Vector3d> surface_normal(const DepthView& depth, const Camera& camera, int u, int v,
                                              int reach = 2);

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

}  // namespace graspfind
