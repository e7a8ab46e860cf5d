// The supporting plane (a table, or a bin's floor) under the objects, fitted to the depth image by RANSAC.
#pragma once

#include "graspfind/types.hpp"

#include <functional>
#include <optional>
#include <vector>

namespace graspfind {

// The supporting plane as inverse depth affine in the pixel: 1/z = a u + b v + c.
// A plane in 3-D has exactly this form for any pinhole camera, so no intrinsics are needed.
struct SupportPlane {
    double a = 0.0, b = 0.0, c = 0.0;
    bool found = false;
    double depth_at(double u, double v) const { return 1.0 / (a * u + b * v + c); }
    //! Whether depth z at pixel (u, v) lies at least min_height_m of depth in front of the plane
    //! (every valid depth where the ray meets the plane behind the camera).
    bool in_front(double u, double v, double z, double min_height_m) const {
        const double z_plane = depth_at(u, v);
        return z_plane <= 0.0 || z_plane - z >= min_height_m;
    }
    //! The plane in the camera frame, normal . X = offset with a unit normal pointing away from the
    //! camera: 1/z = a u + b v + c is the plane (a fx) X + (b fy) Y + (a cx + b cy + c) Z = 1. None
    //! where it is not found or degenerate.
    struct InCamera {
        Eigen::Vector3d normal;
        double offset;
    };
    std::optional<InCamera> in_camera(const Camera& camera) const;
    //! in_camera's normal.
    std::optional<Eigen::Vector3d> normal(const Camera& camera) const;
};

// One pixel the fit reads: (u, v) and its depth, w = 1 / z.
struct PlaneSample {
    double u, v, w;
    double z;  // 1 / w, kept: the inlier test reads it on every draw
};

// The spacing of fit_support_plane's sample grid: about 1500 pixels over a rows x cols image.
int support_grid_step(int rows, int cols);

// The support rule. Objects rest on the support, and the support has almost nothing behind it:
// only what is seen past its edge. A table or a bin's floor has its walls, rims and objects in
// front of it; a wall, a rim or a box's top has the floor behind it. So a plane may be the support
// only when at most half as many samples lie behind it (farther than `tolerance_m` of depth) as on
// it (within that), and the support is the plane with most samples on it among those. The samples
// in front of it are what it holds up, and they hide it: where objects hide most of a bin's floor,
// the little that shows is still the support, as long as it holds two thirds of what is not hidden.
//
// RANSAC (adaptive stopping, at most 200 draws) with fixed seeds (the same frame always gives the
// same plane). Every other draw takes three samples anywhere; the others take one anywhere and
// two within a few cells of it on the sample grid, so a floor that shows only in patches between
// objects is still drawn from three of its own samples. A new best plane is refitted by least
// squares on its inliers and kept if that holds more (LO-RANSAC); the result is least squares on
// the best plane's inliers. `samples` lie on the grid of pixels (step / 2 + i step, step / 2 +
// j step). found = false with fewer than 3 samples, or when no plane may be the support.
//
// `admits`, where given, narrows the planes that may be the support to those it admits (a draw it
// does not admit is skipped, as one that breaks the rule is): a container's floor lies parallel to
// the frame's support, and from the side its near wall's outer face holds more samples.
SupportPlane fit_support_plane(const std::vector<PlaneSample>& samples, int step, double tolerance_m,
                               const std::function<bool(const SupportPlane&)>& admits = {});

// The support among the planes parallel to `reference`: a container's floor, which rests on the
// frame's support. The plane through every sample at the reference's normal is tried (but for
// samples on a plane already tried), so a floor that shows on a few percent of the samples is
// always found: from a camera 60 degrees off vertical a bin's floor held 11 of its 131 samples,
// fit_support_plane's draws of three anywhere came up on it about once in 1,700, and its 200
// draws found it by luck. A plane is taken only where its inliers spread off a line (a row of
// samples at one height, a seam or the foot of a face, is no surface), 3 of them are `interior`
// where that is given (one flag a sample; std::invalid_argument for another count), and `admits`
// admits their own least-squares plane (across a floor tilted too far, a parallel plane's inliers
// are a band, whose own plane tilts with the floor). The best is refitted on its inliers while
// that holds more, may still be the support and is admitted: a floor that tilts a little from the
// reference is found so. found = false where `reference` is not, or no parallel plane may be the support.
SupportPlane fit_parallel_plane(const std::vector<PlaneSample>& samples, int step, const SupportPlane& reference,
                                double tolerance_m, const std::function<bool(const SupportPlane&)>& admits = {},
                                const std::vector<bool>& interior = {});

// The same over a grid of ~1500 valid pixels of the image (support_grid_step apart).
SupportPlane fit_support_plane(const DepthView& depth, double tolerance_m,
                               const std::function<bool(const SupportPlane&)>& admits = {});

}  // namespace graspfind
