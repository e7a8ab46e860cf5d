// Clearance: whether the gripper's two fingers fit beside a candidate's contacts.
//
// The gripper (Config, metres) opens to the pre-grasp width
//   pre_grasp_opening_m = min(width_m + 2 * clearance_margin_m, max_opening_m),
// or, where fingers opened so would be stopped short of finger_depth_m, to the narrowest opening
// up to a second clearance_margin_m a side at which they are not (else the one at which they get
// deepest): a sensor's ragged silhouette puts a contact a pixel or two inside the object's
// outline, and the gripper opens past the outline, as a user's would. It then descends along the
// grasp's approach (the pose attach_pose gives it: z into the surface, x the closing line), stops where a finger first
// strikes something or its tip is finger_depth_m below the contacts, whichever is higher, and closes there. Each finger
// is a box finger_thickness_m along x, beyond the pad's inner face at x = +-pre_grasp_opening_m / 2, and
// finger_pad_width_m along y: its footprint. What it strikes on the way down is a depth reading in its footprint above
// its tip's deepest point (z < finger_depth_m in the grasp frame): a neighbour, a bin wall, the object's own lip, or
// the grasped body itself where it bulges out under the pad. The closing depth is the highest such reading's z (at most
// finger_depth_m, 0 when it is level with the contacts or above), and the candidate passes when the fingers get at
// least min_closing_depth_m below the contacts: stopped deeper, the pads still close on the contacts' side faces, and
// what stopped them (the object's own flank curving out below a contact, a lower neighbour) is under the fingers, not
// between them and the object. Readings in the closing stroke, between a contact and its pad (the object itself, a side
// curving away), never block: the pad meets them as it closes. Nor do readings beside the footprint that only hide part
// of the path from the camera (the grasped body seen along rays tilted from the approach), nor missing readings. The
// readings tested are those onto which each finger's path from finger_depth_m above the contacts down to finger_depth_m
// below projects.
// The palm (palm_width_m along x, the pads' width along y, its underside finger_length_m above the
// tips) comes down the same approach from approach_distance_m back (the pre-grasp pose) and stops on
// the first reading in its footprint above its underside's final place: the tips then end
// finger_length_m below that reading, so a neighbour or a wall more than finger_length_m -
// finger_depth_m above the contacts within the palm's width limits the closing depth. The part of its
// path behind the camera (a close camera), where no reading lies, is left out.
// A reading samples a pixel's footprint, so the surface it saw may reach up to a pixel beyond it
// (a curved flank's widest line lies between two readings): each finger's box is tested grown by
// a pixel's pitch at the grasp's depth along x and y, on every pixel, and across the closing line
// (y) by at least lateral_margin_m: where the hand lands is known only to a millimetre or two.
//
// Without a camera the same test runs in pixels: the fingers are rectangles finger_thickness_px
// by finger_pad_width_px beyond the inner faces at +-(width_px + 2 * clearance_margin_px) / 2
// (at most max_opening_px / 2) along the closing line, the approach is the optical axis, and the
// closing depth is the least depth read there less the contacts' mean depth (at most
// finger_depth_m), against the same min_closing_depth_m.
//
// The test reads O(finger footprint in pixels) depths a candidate, and builds its grasp frame:
// the costliest step a candidate takes. With Config::require_clearance (off by default, README)
// find_grasp runs it on every candidate before scoring and drops those that fail, so they neither
// become grasps nor lend their support to the similar grasps beside them (a grasp whose
// neighbours collide is one a small error breaks). Without it, only the grasps it returns are
// tested, for their report: the same figures, at n_best tests a frame instead of thousands.
#pragma once

#include "graspfind/types.hpp"

#include <optional>
#include <vector>

namespace graspfind {

// Sets the candidate's pre_grasp_opening_m (with a camera), pre_grasp_opening_px,
// closing_depth_m (how far below the contacts the fingertips get before the first reading in
// their way, at most finger_depth_m; 0 when something is in the way above the contacts) and
// clearance_passed (closing_depth_m reached min_closing_depth_m). A candidate whose grasp frame cannot
// be built, or whose finger path reaches behind the camera, fails.
//
// `down`, the supporting plane's normal away from the camera (camera frame), offers a second
// approach: down made perpendicular to the closing line, the way a gripper comes from above the
// table. It is tried where the fingers along the surface's normal are stopped short (the inside of
// a mug's far wall seen through its rim, a bowl's wall) and kept where they get deeper along it.
// The approach tested is left in candidate.approach, which attach_pose then uses.
void check_clearance(Candidate& candidate, const DepthView& depth, const std::optional<Camera>& camera,
                     const Config& config, const std::optional<Eigen::Vector3d>& down = std::nullopt);

// check_clearance on every candidate, and the failing ones erased (the others keep their order).
// Returns how many were erased.
int drop_blocked(std::vector<Candidate>& candidates, const DepthView& depth, const std::optional<Camera>& camera,
                 const Config& config, const std::optional<Eigen::Vector3d>& down = std::nullopt);

}  // namespace graspfind
