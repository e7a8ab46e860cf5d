// Stage 2: antipodal contact pairs, the report's search made physical.
//
// From every edge pixel p1 (magnitude >= edge_threshold) the search walks inward, against the
// gradient (the gradient of depth points from the nearer surface to the farther one, so
// "inward" is onto the object), one pixel of the dominant axis at a time, up to the gripper's
// maximum opening. It starts only on the near side of a depth step, so the contact lies on the
// object. While walking, the surface must stay flat: each depth lies within
// flatness_tolerance_m of the plane fitted to the depths walked so far (fitted in inverse depth,
// which is exactly affine along an image line for a plane). The walk ends at the first pixel
// that leaves that plane:
//   - nearer than the plane: something stands in front, no pair;
//   - farther (a depth step, or the crease where a top face turns into a side face that a
//     tilted camera sees): the last flat pixel is the partner p2, kept only if the gradient there
//     points the opposite way (within antipodal_tolerance of pi) and both contact normals lie in
//     the friction cone (half-angle atan(friction_coef)) around the closing line p1 -> p2.
// Pairs whose walk meets invalid depth or the image border are dropped, and so are pairs whose
// midpoint lies on no object (objects.hpp). Each kept pair is a Candidate with the report's
// centre (p1 + p2) / 2, width |p2 - p1| and angle (pi/2 - atan2(dy, dx)) mod pi, y up.
// With a camera the maximum opening in pixels is max_opening_m * fx / z at p1 and the minimum
// width min_width_m likewise; without one, max_opening_px and min_width_px.
#pragma once

#include "graspfind/gradient.hpp"
#include "graspfind/objects.hpp"
#include "graspfind/types.hpp"

#include <array>
#include <optional>
#include <utility>
#include <vector>

namespace graspfind {

// Why edge pixels gave no candidate: each edge pixel is counted once, under the first test it
// failed, in the order the search applies them (or as a candidate).
struct SearchCounts {
    long long edge_pixels = 0;     //!< find_edges' list
    long long far_side = 0;        //!< on the far side of its step: no farther depth just outward
    long long no_normal = 0;       //!< no gradient around it to give a normal
    long long corner = 0;          //!< p1's pad patch unstable: a corner, or curved past the friction cone
    long long steep_surface = 0;   //!< the surface beside it steeper than max_surface_slope
    long long hole = 0;            //!< the walk met a pixel with no reading
    long long border = 0;          //!< the walk reached the image border
    long long not_flat = 0;        //!< the walked surface rose off its plane (something in front)
    long long too_wide = 0;        //!< still on the surface at the maximum opening
    long long no_opposite = 0;     //!< the far normal not opposite (or none there)
    long long width = 0;           //!< narrower than min_width (or wider than the opening)
    long long antipodal = 0;       //!< the two edges not parallel within antipodal_tolerance
    long long friction = 0;        //!< the closing line outside a contact's friction cone
    long long partner_corner = 0;  //!< p2's pad patch unstable: a corner, or curved past the friction cone
    long long off_object = 0;      //!< the midpoint on no object
    long long fixture = 0;         //!< the midpoint on a region larger than max_object_size (bin walls)
    long long candidates = 0;      //!< kept
};

//! The counts by name, in the order above: Explanation.search (Python) and graspfind_cli --explain.
inline std::array<std::pair<const char*, long long>, 17> named(const SearchCounts& c) {
    return {{{"edge_pixels", c.edge_pixels},
             {"far_side", c.far_side},
             {"no_normal", c.no_normal},
             {"corner", c.corner},
             {"steep_surface", c.steep_surface},
             {"hole", c.hole},
             {"border", c.border},
             {"not_flat", c.not_flat},
             {"too_wide", c.too_wide},
             {"no_opposite", c.no_opposite},
             {"width", c.width},
             {"antipodal", c.antipodal},
             {"friction", c.friction},
             {"partner_corner", c.partner_corner},
             {"off_object", c.off_object},
             {"fixture", c.fixture},
             {"candidates", c.candidates}}};
}

//! The report's grasp angle for a closing direction (du, dv) in pixel coordinates (v down).
double grasp_angle(double du, double dv);

// The search from the edge pixels (find_edges' list: raster order is fastest, any order is read;
// an index outside the image is an std::invalid_argument) on the gradient and the object
// regions, both computed where read (the pipeline's path). With a camera
// and a found supporting plane, only surfaces within max_surface_slope of
// that plane are grasped across (top faces; not the side faces a tilted camera sees). No
// default: a forgotten plane silently turned that test off once (the bench's staged path).
// `counts`, where given, receives why each edge pixel gave or did not give a candidate.
// `blend_px`: how many pixels at a step a sensor may have blended into a depth between its two
// sides; the walk starts past those (the pipeline gives 2 for a frame with a sensor's noise,
// conditioning.hpp's blend_px_for, and 0 for a rendered one).
std::vector<Candidate> search_pairs(const DepthView& depth, const std::vector<int>& edges, GradientTiles& gradient,
                                    ObjectRegions& objects, const std::optional<Camera>& camera, const Config& config,
                                    const SupportPlane& support, SearchCounts* counts = nullptr, int blend_px = 0);

}  // namespace graspfind
