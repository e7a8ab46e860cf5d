#include "graspfind/score.hpp"

#include "random_candidates.hpp"

#include <gtest/gtest.h>

using namespace graspfind;
using graspfind::test::random_candidates;

namespace {

Similarity tolerances(double radius_px = 10.0) {
    return Similarity{radius_px, 0.2, 8.0, 1.0};
}

void expect_identical(const std::vector<Score>& a, const std::vector<Score>& b) {
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t i = 0; i < a.size(); ++i) {
        ASSERT_EQ(a[i].support, b[i].support) << "candidate " << i;
        ASSERT_EQ(a[i].balance_px, b[i].balance_px) << "candidate " << i;
        ASSERT_EQ(a[i].score, b[i].score) << "candidate " << i;
    }
}

Candidate at(double u, double v, double angle = 0.0, double width = 30.0) {
    Candidate c;
    c.center = {u, v};
    c.angle = angle;
    c.width_px = width;
    c.depth = 0.6;
    return c;
}

}  // namespace

TEST(SpatialHashScore, MatchesBruteForceOnRandomCandidates) {
    const int cases = test::test_cases(20);
    for (int seed = 0; seed < cases; ++seed) {
        for (std::size_t n : {0u, 1u, 2u, 17u, 300u, 2000u}) {
            for (double extent : {20.0, 200.0, 2000.0}) {  // dense to sparse
                const auto c = random_candidates(n, extent, static_cast<std::uint32_t>(seed));
                expect_identical(score_candidates(c, tolerances()), score_candidates_brute_force(c, tolerances()));
            }
        }
    }
}

TEST(SpatialHashScore, MatchesBruteForceWhenCentresLieOnCellBorders) {
    for (double radius : {10.0, 0.1, 7.3}) {
        // Snapped to multiples of the radius: many pairs exactly one radius apart.
        const auto c = random_candidates(1500, 40 * radius, 3, radius);
        expect_identical(score_candidates(c, tolerances(radius)), score_candidates_brute_force(c, tolerances(radius)));
    }
}

TEST(SpatialHashScore, MatchesBruteForceWhenAllCandidatesShareOneCell) {
    const auto c = random_candidates(400, 1.0, 11);
    expect_identical(score_candidates(c, tolerances()), score_candidates_brute_force(c, tolerances()));
}

TEST(SpatialHashScore, MatchesBruteForceWithAnglesOutsideZeroToPi) {
    // A caller's angles, shifted by whole turns of pi: the pairs the fmod must fold.
    auto c = random_candidates(1500, 300.0, 5);
    for (std::size_t i = 0; i < c.size(); ++i) c[i].angle += M_PI * static_cast<double>(static_cast<int>(i % 7) - 3);
    expect_identical(score_candidates(c, tolerances()), score_candidates_brute_force(c, tolerances()));
}

TEST(SimilarityScore, CountsOnlyCandidatesCloseInCentreAngleAndWidth) {
    const std::vector<Candidate> c = {at(0, 0),
                                      at(5, 0),
                                      at(0, 20),
                                      at(3, 0, 1.0),
                                      at(2, 0, 0.0, 50.0),
                                      at(1, 0, M_PI - 0.05)};  // the last is close mod pi
    const auto s = score_candidates(c, tolerances());
    EXPECT_EQ(s[0].support, 2);  // at(5, 0) and the one at angle pi - 0.05
    EXPECT_EQ(s[2].support, 0);
    EXPECT_EQ(s[3].support, 0);
    EXPECT_EQ(s[4].support, 0);
}

TEST(SimilarityScore, AnglesOutsideZeroToPiAreComparedModPi) {
    // A caller's candidates may carry any angle: 3 pi + 0.05 is the grasp at 0.05, -0.05 the one at pi - 0.05.
    const Similarity s = tolerances();
    EXPECT_TRUE(similar(at(0, 0, 0.0), at(1, 0, 3 * M_PI + 0.05), s));
    EXPECT_TRUE(similar(at(0, 0, 0.02), at(1, 0, -0.05), s));
    EXPECT_TRUE(similar(at(0, 0, M_PI - 0.02), at(1, 0, 2 * M_PI + 0.01), s));
    EXPECT_FALSE(similar(at(0, 0, 0.0), at(1, 0, 3 * M_PI + 1.0), s));
    EXPECT_FALSE(similar(at(0, 0, 0.0), at(1, 0, M_PI / 2), s));
}

TEST(SimilarityScore, TheCentralGraspOfAGroupWinsThroughItsRanges) {
    // The report's figure: grasps side by side along the jaw axis. Angle 0 closes vertically,
    // so the jaw axis is the image's u axis. With a radius covering the group, every grasp
    // has the same support and the middle one reaches furthest on both sides.
    std::vector<Candidate> c;
    for (int i = 0; i < 7; ++i) c.push_back(at(10.0 + 2.0 * i, 50.0));
    const auto s = score_candidates(c, tolerances(20.0));
    for (const Score& x : s) EXPECT_EQ(x.support, 6);
    for (std::size_t i = 0; i < c.size(); ++i) {
        if (i != 3) {
            EXPECT_LT(s[i].score, s[3].score) << i;
        }
    }
    EXPECT_DOUBLE_EQ(s[3].balance_px, 6.0);
    EXPECT_DOUBLE_EQ(s[0].balance_px, 0.0);
}

TEST(SimilarityScore, MetricTolerancesScaleWithTheCandidatesDepth) {
    Config config;
    const Camera camera{600.0, 600.0, 320.0, 240.0};
    std::vector<Candidate> c = {at(0, 0)};
    c[0].depth = 0.6;
    const Similarity near = similarity_for(c, camera, config);
    c[0].depth = 1.2;
    const Similarity far = similarity_for(c, camera, config);
    EXPECT_DOUBLE_EQ(near.radius_px, config.similarity_radius_m * 600.0 / 0.6);
    EXPECT_DOUBLE_EQ(far.radius_px, near.radius_px / 2);
    EXPECT_DOUBLE_EQ(similarity_for(c, std::nullopt, config).radius_px, config.similarity_radius_px);
    // Alternates lie a finger pad's width apart, at the same scale.
    EXPECT_DOUBLE_EQ(near.alternate_radius_px, config.finger_pad_width_m * 600.0 / 0.6);
    EXPECT_DOUBLE_EQ(far.alternate_radius_px, near.alternate_radius_px / 2);
    EXPECT_DOUBLE_EQ(similarity_for(c, std::nullopt, config).alternate_radius_px, config.finger_pad_width_px);
}
