#include "graspfind/spatial_hash.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <set>
#include <stdexcept>

using namespace graspfind;

namespace {

// The indices within `radius` of point i, by brute force and through the hash.
std::set<std::size_t> near_brute(const std::vector<Eigen::Vector2d>& p, std::size_t i, double radius) {
    std::set<std::size_t> out;
    for (std::size_t j = 0; j < p.size(); ++j)
        if ((p[i] - p[j]).squaredNorm() <= radius * radius) out.insert(j);
    return out;
}

std::set<std::size_t> near_hash(const SpatialHash& h, const std::vector<Eigen::Vector2d>& p, std::size_t i,
                                double radius) {
    std::set<std::size_t> out;
    h.for_each_near(i, [&](std::size_t j) {
        if ((p[i] - p[j]).squaredNorm() <= radius * radius) out.insert(j);
    });
    return out;
}

}  // namespace

TEST(SpatialHash, FindsEveryNeighbourWithinTheRadius) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> pos(-50.0, 50.0);
    std::vector<Eigen::Vector2d> p(500);
    for (auto& x : p) x = {pos(rng), pos(rng)};
    const double radius = 6.5;
    const SpatialHash h(p, radius);
    for (std::size_t i = 0; i < p.size(); ++i) EXPECT_EQ(near_hash(h, p, i, radius), near_brute(p, i, radius));
}

TEST(SpatialHash, PointsExactlyOneRadiusApartOnCellBordersAreNeighbours) {
    const double radius = 0.1;  // not exactly representable: rounding at the borders matters
    std::vector<Eigen::Vector2d> p;
    for (int i = -20; i <= 20; ++i)
        for (int j = -3; j <= 3; ++j) p.push_back({i * radius, j * radius});
    const SpatialHash h(p, radius);
    for (std::size_t i = 0; i < p.size(); ++i) EXPECT_EQ(near_hash(h, p, i, radius), near_brute(p, i, radius));
}

TEST(SpatialHash, AllPointsInOneCell) {
    std::vector<Eigen::Vector2d> p(100, Eigen::Vector2d(3.0, 4.0));
    const SpatialHash h(p, 10.0);
    EXPECT_EQ(h.occupied_cells(), 1u);
    EXPECT_EQ(near_hash(h, p, 0, 10.0).size(), 100u);
}

TEST(SpatialHash, CellPairsHoldEveryPairWithinTheRadiusExactlyOnce) {
    // Spread out, on cell borders and all in one place: the pairs (i < j) within the radius by
    // brute force, each met once in for_each_cell_pair (same-cell runs taken with k < m).
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> pos(-30.0, 30.0);
    std::vector<std::vector<Eigen::Vector2d>> sets(3);
    for (int i = 0; i < 400; ++i) sets[0].push_back({pos(rng), pos(rng)});
    for (int i = -10; i <= 10; ++i)
        for (int j = -3; j <= 3; ++j) sets[1].push_back({i * 0.1, j * 0.1});
    sets[2].assign(50, Eigen::Vector2d(1.0, 2.0));
    for (const double radius : {4.5, 0.1}) {
        for (const auto& p : sets) {
            const SpatialHash h(p, radius);
            std::multiset<std::pair<std::size_t, std::size_t>> met;
            h.for_each_cell_pair([&](SpatialHash::Run a, SpatialHash::Run b) {
                for (std::uint32_t k = a.begin; k < a.end; ++k) {
                    for (std::uint32_t m = a == b ? k + 1 : b.begin; m < b.end; ++m) {
                        const std::size_t i = h.order()[k], j = h.order()[m];
                        if ((p[i] - p[j]).squaredNorm() <= radius * radius)
                            met.insert({std::min(i, j), std::max(i, j)});
                    }
                }
            });
            std::multiset<std::pair<std::size_t, std::size_t>> expected;
            for (std::size_t i = 0; i < p.size(); ++i)
                for (std::size_t j = i + 1; j < p.size(); ++j)
                    if ((p[i] - p[j]).squaredNorm() <= radius * radius) expected.insert({i, j});
            EXPECT_FALSE(expected.empty());
            EXPECT_EQ(met, expected) << "radius " << radius << ", " << p.size() << " points";
        }
    }
}

TEST(SpatialHash, RejectsANonPositiveRadiusAndNonFinitePoints) {
    EXPECT_THROW(SpatialHash({}, 0.0), std::invalid_argument);
    EXPECT_THROW(SpatialHash({Eigen::Vector2d(std::nan(""), 0.0)}, 1.0), std::invalid_argument);
    EXPECT_THROW(SpatialHash({Eigen::Vector2d(1e300, 0.0)}, 1.0), std::invalid_argument);
}
