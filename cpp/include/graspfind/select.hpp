// Stage 4: the N best grasps, as the report's getNBest.
//
// Candidates are ranked by score (ties by their order from the search, so the result is
// deterministic). A candidate similar to one already chosen is skipped (non-maximum
// suppression with the scoring's own similarity), so two picks are two different grasps.
// First every object gets up to grasps_per_object picks (the report: the two best grasps of
// every block), then the rest are filled by score up to n_best. The result is sorted by score.
// Where fewer than n_best are apart (a small object: one similarity radius holds every grasp at
// an angle), the places left go to alternates, after them in score order: similar candidates
// whose centres lie farther than similarity.alternate_radius_px (a finger pad's width) from
// every grasp listed.
#pragma once

#include "graspfind/score.hpp"
#include "graspfind/types.hpp"

#include <functional>
#include <vector>

namespace graspfind {

// A grasp's quality in [0, 1]: its support over the most support a candidate can have, so that
// it means the same at any distance and resolution (support itself grows with the similarity
// radius in pixels). The search makes at most one candidate per contact pixel on each of the two
// edges, and similar candidates have centres within radius_px: along a straight pair of edges at
// least 2 radius_px long that is 2 (2 radius_px + 1) candidates, less this one. Clamped to 1
// (a thick or jagged edge can give a few more).
double quality_of(int support, const Similarity& similarity);

std::vector<Grasp> select_best(const std::vector<Candidate>& candidates, const std::vector<Score>& scores,
                               const Similarity& similarity, int grasps_per_object, int n_best);

// Tests the gripper on a grasp about to be chosen, records what it found on it (clearance.hpp's
// fields) and says whether the fingers fit.
using FitTest = std::function<bool(Grasp&)>;

// select_best with the gripper asked as it chooses: a candidate about to be chosen is first put to
// `fits` (once, and only then: the test costs more than the choice). One that fits is chosen as
// select_best would; one that does not is set aside and takes neither its object's quota nor a
// place, so the next fitting grasp of its object is chosen instead, or one beside it: a blocked
// grasp suppresses none of the similar ones, a few millimetres over, until eight similar ones
// have been set aside (then the rest are, untested), and the choice ends once eight times n_best
// have been set aside in all: bounds on the tests, so that a frame where nothing fits costs tests
// in proportion to n_best. The places left then go to alternates that fit (tested as they are
// taken, within the same bound), then to the set-aside ones, by score, still apart from those
// chosen. The result: the grasps apart that fit, by score, the alternates, by score, then those
// that do not fit, by score.
std::vector<Grasp> select_fitting(const std::vector<Candidate>& candidates, const std::vector<Score>& scores,
                                  const Similarity& similarity, int grasps_per_object, int n_best, const FitTest& fits);

}  // namespace graspfind
