#include "graspfind/spatial_hash.hpp"

#include <gtest/gtest.h>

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

TEST(SpatialHash, RejectsANonPositiveRadiusAndNonFinitePoints) {
    EXPECT_THROW(SpatialHash({}, 0.0), std::invalid_argument);
    EXPECT_THROW(SpatialHash({Eigen::Vector2d(std::nan(""), 0.0)}, 1.0), std::invalid_argument);
    EXPECT_THROW(SpatialHash({Eigen::Vector2d(1e300, 0.0)}, 1.0), std::invalid_argument);
}
