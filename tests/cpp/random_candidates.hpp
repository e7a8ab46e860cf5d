// Seeded random candidate sets for the scoring tests and benchmarks.
#pragma once

#include "graspfind/types.hpp"

#include <cstdlib>
#include <random>
#include <string>
#include <vector>

namespace graspfind::test {

// `n` candidates with centres uniform in [0, extent_px)^2, angles in [0, pi), widths 20..60 px.
// `grid_px` > 0 snaps the centres to multiples of it (to land on cell borders).
inline std::vector<Candidate> random_candidates(std::size_t n, double extent_px, std::uint32_t seed,
                                                double grid_px = 0.0) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> pos(0.0, extent_px), angle(0.0, 3.14159), width(20.0, 60.0);
    std::vector<Candidate> out(n);
    for (Candidate& c : out) {
        c.center = {pos(rng), pos(rng)};
        if (grid_px > 0.0) c.center = (c.center / grid_px).array().round().matrix() * grid_px;
        c.angle = angle(rng);
        c.width_px = width(rng);
        c.depth = 0.6;
        c.object_id = 1;
    }
    return out;
}

//! Number of random cases: GRASPFIND_TEST_CASES raises it in long CI runs.
inline int test_cases(int fallback) {
    const char* env = std::getenv("GRASPFIND_TEST_CASES");
    return env ? std::max(1, std::atoi(env)) : fallback;
}

}  // namespace graspfind::test
