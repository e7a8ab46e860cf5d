// The outward normal of a depth edge in the image, read from the gradient over a 5 x 5 window,
// and the tests the search builds on it: whether a normal agrees with an expected one within
// the friction cone, the normal of a crease (where a top face turns into a side face), whether
// a finger pad's contact patch there is stable, and on which side of its step an edge pixel
// lies. A unit of its own: the search asks it at both contacts and along both edges.
#pragma once

#include "graspfind/gradient.hpp"
#include "graspfind/types.hpp"

#include "walk.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <optional>

namespace graspfind {

//! A unit normal in pixel coordinates, u right and v down.
struct ImageNormal {
    double u = 0.0, v = 0.0;
};

//! The sum of a window's gradients that agree with a direction (raster order).
struct GradientSum {
    double x = 0.0, y = 0.0;
};

// An angle tolerance decided on the dot product of two unit vectors: whether the angle between
// them, acos(clamp(dot, -1, 1)), exceeds `angle`. Where dot is clearly off cos(angle), the
// comparison of the two decides (acos and cos are each within an ulp or two, and 1e-9 in dot is
// at least 1e-9 in angle); only near the boundary is acos itself computed.
class AngleBound {
public:
    explicit AngleBound(double angle)
        : angle_(angle),
          cos_(std::cos(angle)),
          clearly_beyond_(cos_ - 1e-9 - 1e-12),
          clearly_within_(cos_ + 1e-9 + 1e-12) {}

    bool exceeded(double dot) const {
        if (dot < cos_ - 1e-9) return true;
        if (dot > cos_ + 1e-9) return false;
        return std::acos(std::clamp(dot, -1.0, 1.0)) > angle_;
    }
    // A band 1e-12 wider than exceeded's, for tests that compare the dot product through squares
    // (agrees_at_step): outside it they decide as exceeded does.
    double clearly_beyond() const { return clearly_beyond_; }
    double clearly_within() const { return clearly_within_; }

private:
    double angle_, cos_, clearly_beyond_, clearly_within_;
};

// The edge normals of one frame: the gradient tiles (computed where read) and, for creases, the
// depth and the camera. The tiles, depth and camera must outlive it.
class EdgeNormals {
public:
    // Reads config's antipodal_tolerance, friction_coef and flatness_tolerance_m.
    EdgeNormals(const DepthView& depth, GradientTiles& gradient, const std::optional<Camera>& camera,
                const Config& config);

    // Whether on_near_side may hold at the edge pixel (r, c) of depth z1, from the depths alone:
    // some valid depth within two pixels is farther than z1 by flatness_tolerance_m.
    bool may_be_near_side(int r, int c, double z1) const;
    // Whether (r, c) lies on the near side of its step, so a contact there is on the object:
    // within two pixels along the outward normal n the depth is farther by flatness_tolerance_m.
    bool on_near_side(int r, int c, const ImageNormal& n, double z1) const;

    // The sum of the gradients within 2 pixels of (r, c) (clipped to the image) that agree with
    // (gx0, gy0), gx gx0 + gy gy0 > 0, in raster order.
    GradientSum agreeing_sum(int r, int c, double gx0, double gy0) const;

    // Outward unit normal at (r, c). A single central difference on a staircase edge points up
    // to 45 degrees off (it sees the step in x or in y only), so the normal is the sum of the
    // gradients within 2 pixels that agree with (gx0, gy0): the pixel's own gradient or, where
    // the walk ends, the direction expected there. None when no gradient there agrees.
    std::optional<ImageNormal> normal_at(int r, int c, double gx0, double gy0) const;

    // Whether the step edge's normal at (r, c), expecting the outward normal n, lies inside the
    // friction cone around it (atan(friction_coef)): normal_at and outside_friction_cone,
    // decided without a root wherever it can be (see normals.cpp).
    bool agrees_at_step(int r, int c, const ImageNormal& n) const;

    // The outward normal of the crease at the interior pixel (r, c) where the plane `top`
    // (normal . X = normal . point, camera frame) turns into the face seen there. Needs the camera.
    // None where a neighbour has no reading or the faces' inverse depths do not differ.
    std::optional<ImageNormal> crease_normal(const Eigen::Vector3d& top_normal, const Eigen::Vector3d& top_point, int r,
                                             int c) const;

    // Whether the angle between two unit vectors with dot product `dot` exceeds
    // antipodal_tolerance (the two contacts' edges are not parallel enough).
    bool beyond_antipodal_tolerance(double dot) const { return antipodal_.exceeded(dot); }
    // Whether it exceeds the friction cone's half-angle, atan(friction_coef).
    bool outside_friction_cone(double dot) const { return friction_cone_.exceeded(dot); }

    // Whether a finger pad's contact patch, the stretch of edge within half_length_px of (r, c)
    // along it, holds the pad stably: the edge's normal agrees with n (within the friction cone,
    // `agrees(y, x)`) at both ends of the patch and half-way to each. A force along n then stays
    // inside the cone wherever on the patch the pad bears, so the contact neither slides nor
    // rolls off. That bounds the edge's curvature (radius at least half_length_px /
    // atan(friction_coef): 8.6 mm for the default 8 mm pad contact and friction 0.5, so cans,
    // mugs and rounded lumps pass) and rejects corners, where the normal turns by a right angle. Samples
    // must be interior pixels; the ends are tried first, as they fail most.
    template <typename Agrees>
    bool on_stable_patch(int r, int c, const ImageNormal& n, double half_length_px, const Agrees& agrees) const {
        for (const double fraction : {1.0, 0.5}) {
            for (const double side : {-1.0, 1.0}) {
                const double s = side * fraction * half_length_px;
                const int x = round_to_int(c - n.v * s);
                const int y = round_to_int(r + n.u * s);
                if (x < 1 || y < 1 || x + 1 >= cols_ || y + 1 >= rows_ || !agrees(y, x)) return false;
            }
        }
        return true;
    }

private:
    //! The farthest valid depth within two pixels of (r, c), 0 where none is valid.
    double farthest_within_two(int r, int c) const;

    const DepthView& depth_;
    GradientTiles& gradient_;
    const std::optional<Camera>& camera_;
    const int rows_, cols_;
    const AngleBound antipodal_;      // between the two contacts' edges
    const AngleBound friction_cone_;  // over a contact's patch (agrees_at_step)
    const double flatness_tolerance_m_;
    const bool contiguous_float_;  // rows readable as float arrays
};

}  // namespace graspfind
