#include "graspfind/select.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <stdexcept>

namespace graspfind {

double quality_of(int support, const Similarity& similarity) {
    const double most = 2.0 * (2.0 * similarity.radius_px + 1.0) - 1.0;
    return std::clamp(static_cast<double>(support) / most, 0.0, 1.0);
}

namespace {

void check_selection_inputs(const std::vector<Candidate>& candidates, const std::vector<Score>& scores,
                            int grasps_per_object, int n_best) {
    if (scores.size() != candidates.size()) {
        throw std::invalid_argument("scores: " + std::to_string(scores.size()) + " scores for " +
                                    std::to_string(candidates.size()) + " candidates");
    }
    if (n_best < 1) throw std::invalid_argument("n_best: must be at least 1, got " + std::to_string(n_best));
    if (grasps_per_object < 0) {
        throw std::invalid_argument("grasps_per_object: must be non-negative, got " +
                                    std::to_string(grasps_per_object));
    }
    for (std::size_t i = 0; i < scores.size(); ++i) {
        if (std::isnan(scores[i].score)) {  // no order: the ranking below would be arbitrary
            throw std::invalid_argument("scores: score " + std::to_string(i) + " is NaN");
        }
    }
}

Grasp grasp_of(const Candidate& candidate, const Score& score, const Similarity& similarity) {
    Grasp g;
    static_cast<Candidate&>(g) = candidate;
    g.score = score.score;
    g.support = score.support;
    g.quality = quality_of(g.support, similarity);
    return g;
}

}  // namespace

// select_best is this with `fits` empty: every candidate fits, untested.
std::vector<Grasp> select_fitting(const std::vector<Candidate>& candidates, const std::vector<Score>& scores,
                                  const Similarity& similarity, int grasps_per_object, int n_best,
                                  const FitTest& fits) {
    check_selection_inputs(candidates, scores, grasps_per_object, n_best);
    std::vector<std::size_t> ranked(candidates.size());
    std::iota(ranked.begin(), ranked.end(), std::size_t{0});
    std::stable_sort(ranked.begin(), ranked.end(),
                     [&](std::size_t a, std::size_t b) { return scores[a].score > scores[b].score; });

    std::vector<Grasp> chosen, set_aside;              // each in the order taken
    std::vector<bool> seen(candidates.size(), false);  // chosen or set aside
    // A candidate similar to one chosen is suppressed, and so is one similar to kTriesBesideBlocked
    // set aside: the fingers were tried that often around it and did not fit (a bound on the
    // tests, each of which costs tens of microseconds, on a pile whose every grasp is blocked).
    constexpr int kTriesBesideBlocked = 8;
    // And at most kSetAsidePerPlace times n_best set aside in all: a frame where nothing fits (boxes
    // closer than a finger, every cluster tried eight times) costs tests in proportion to the
    // places asked for, not to its candidates.
    constexpr std::size_t kSetAsidePerPlace = 8;
    // Whether a grasp is similar to candidate i, by `by` (which must outlive the predicate).
    const auto near_to = [&](std::size_t i, const Similarity& by) {
        return [&candidates, &by, i](const Candidate& g) { return similar(candidates[i], g, by); };
    };
    const auto beside_blocked = [&](std::size_t i) {
        return std::count_if(set_aside.begin(), set_aside.end(), near_to(i, similarity)) >= kTriesBesideBlocked;
    };
    auto suppressed = [&](std::size_t i) {
        return std::any_of(chosen.begin(), chosen.end(), near_to(i, similarity)) || beside_blocked(i);
    };
    // Chooses candidate i if it fits, else sets it aside; whether it was chosen.
    auto take = [&](std::size_t i) {
        seen[i] = true;
        Grasp g = grasp_of(candidates[i], scores[i], similarity);
        const bool fit = !fits || fits(g);
        (fit ? chosen : set_aside).push_back(std::move(g));
        return fit;
    };
    const auto limit = static_cast<std::size_t>(n_best);
    const std::size_t most_set_aside = kSetAsidePerPlace * limit;
    const auto done = [&] { return chosen.size() == limit || set_aside.size() == most_set_aside; };
    std::map<int, int> per_object;
    for (std::size_t i : ranked) {  // quota per object
        if (done()) break;
        int& count = per_object[candidates[i].object_id];
        if (count >= grasps_per_object || suppressed(i)) continue;
        if (take(i)) ++count;
    }
    for (std::size_t i : ranked) {  // fill by score
        if (done()) break;
        if (seen[i] || suppressed(i)) continue;
        take(i);
    }
    const auto by_score = [](const Grasp& a, const Grasp& b) { return a.score > b.score; };
    std::stable_sort(chosen.begin(), chosen.end(), by_score);
    // Alternates, in score order after the grasps apart: on a small object one similarity radius
    // holds every grasp at an angle, so few are apart, and a user whose first grasp fails (the arm
    // cannot reach it, the object slips) wants the next one that fits beside it. Each is a pad's
    // width from every grasp listed, and none beside a place where the fingers were already tried
    // kTriesBesideBlocked times; those that do not fit count against the same bound on tests.
    if (similarity.alternate_radius_px > 0.0) {
        Similarity same = similarity;
        same.radius_px = similarity.alternate_radius_px;
        for (std::size_t i : ranked) {  // in score order: taken after the sort above, they stay so
            if (done()) break;
            if (seen[i] || std::any_of(chosen.begin(), chosen.end(), near_to(i, same)) || beside_blocked(i)) continue;
            take(i);
        }
    }
    std::stable_sort(set_aside.begin(), set_aside.end(), by_score);
    for (Grasp& g : set_aside) {  // the places left, to grasps that do not fit, apart from all chosen
        if (chosen.size() == limit) break;
        const bool apart =
            std::none_of(chosen.begin(), chosen.end(), [&](const Candidate& c) { return similar(g, c, similarity); });
        if (apart) chosen.push_back(std::move(g));
    }
    return chosen;
}

std::vector<Grasp> select_best(const std::vector<Candidate>& candidates, const std::vector<Score>& scores,
                               const Similarity& similarity, int grasps_per_object, int n_best) {
    return select_fitting(candidates, scores, similarity, grasps_per_object, n_best, FitTest{});
}

}  // namespace graspfind
