// Stage 3: the report's similarity counting, with its "ranges", on a spatial hash.
//
// Two candidates are similar when their centres lie within radius_px of each other, their
// angles differ by at most angle_tolerance (mod pi) and their widths by at most
// width_tolerance_px. A candidate's support is the number of other candidates similar to it.
// The report's ranges: over the similar candidates, the report kept the extreme coordinates
// of their contacts, so that a grasp in the middle of a group (whose neighbours reach out on
// both sides) wins over one at the end. Here that is measured along the candidate's jaw axis
// (perpendicular to its closing direction): lo and hi are the smallest and largest offsets of
// the similar centres along that axis (taken with 0), and balance_px = min(-lo, hi).
//   score = support + range_weight * balance_px / radius_px
// The balance term is at most range_weight, so support ranks first and the ranges break ties.
// score_candidates_brute_force compares every pair (the report's O(n^2) method) and gives
// exactly the same scores; score_candidates does the same work on a spatial hash.
#pragma once

#include "graspfind/types.hpp"

#include <optional>
#include <vector>

namespace graspfind {

struct Similarity {
    double radius_px = 0.0;
    double angle_tolerance = 0.0;  //!< rad
    double width_tolerance_px = 0.0;
    double range_weight = 0.0;
    // Where too few grasps are apart, select_fitting lists alternates beside them: similar ones
    // whose centres are still farther than this from every grasp listed (a finger pad's width:
    // nearer, at the same angle and width, both pads bear on the same patches). 0: no alternates.
    double alternate_radius_px = 0.0;
};

// The pixel tolerances for a candidate set. With a camera, the metric tolerances converted at
// the candidates' median depth (one radius for the whole set keeps similarity symmetric);
// without one, the configured pixel values.
Similarity similarity_for(const std::vector<Candidate>& candidates, const std::optional<Camera>& camera,
                          const Config& config);

//! Whether a and b are similar; symmetric.
bool similar(const Candidate& a, const Candidate& b, const Similarity& similarity);

std::vector<Score> score_candidates(const std::vector<Candidate>& candidates, const Similarity& similarity);
std::vector<Score> score_candidates_brute_force(const std::vector<Candidate>& candidates, const Similarity& similarity);

}  // namespace graspfind
