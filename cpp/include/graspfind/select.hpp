// Stage 4: the N best grasps, as the report's getNBest.
//
// Candidates are ranked by score (ties by their order from the search, so the result is
// deterministic). A candidate similar to one already chosen is skipped (non-maximum
// suppression with the scoring's own similarity), so two picks are two different grasps.
// First every object gets up to grasps_per_object picks (the report: the two best grasps of
// every block), then the rest are filled by score up to n_best. The result is sorted by score.
#pragma once

#include "graspfind/score.hpp"
#include "graspfind/types.hpp"

#include <vector>

namespace graspfind {

std::vector<Grasp> select_best(const std::vector<Candidate>& candidates, const std::vector<Score>& scores,
                               const Similarity& similarity, int grasps_per_object, int n_best);

}  // namespace graspfind
