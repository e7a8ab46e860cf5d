#include "graspfind/select.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

using namespace graspfind;

namespace {

Candidate on_object(int object_id, double u, double angle = 0.0) {
    Candidate c;
    c.center = {u, 10.0};
    c.angle = angle;
    c.width_px = 30.0;
    c.depth = 0.6;
    c.object_id = object_id;
    return c;
}

Score scored(double score) {
    Score s;
    s.score = score;
    s.support = static_cast<int>(score);
    return s;
}

const Similarity kSimilarity{5.0, 0.2, 8.0, 1.0};

}  // namespace

TEST(SelectBest, EveryObjectGetsItsQuotaBeforeTheRestAreFilledByScore) {
    // Object 1 has the four best candidates, far apart; object 2 only weak ones.
    const std::vector<Candidate> c = {on_object(1, 0),   on_object(1, 100), on_object(1, 200), on_object(1, 300),
                                      on_object(2, 400), on_object(2, 500), on_object(2, 600)};
    const std::vector<Score> s = {scored(90), scored(80), scored(70), scored(60), scored(5), scored(4), scored(3)};
    const auto best = select_best(c, s, kSimilarity, 2, 4);
    ASSERT_EQ(best.size(), 4u);
    int object_2 = 0;
    for (const Grasp& g : best) object_2 += g.object_id == 2 ? 1 : 0;
    EXPECT_EQ(object_2, 2);
    EXPECT_DOUBLE_EQ(best[0].score, 90);
    EXPECT_DOUBLE_EQ(best[1].score, 80);
    for (std::size_t i = 1; i < best.size(); ++i) EXPECT_GE(best[i - 1].score, best[i].score) << "sorted by score";
}

TEST(SelectBest, FillsUpByScoreAfterTheQuota) {
    const std::vector<Candidate> c = {on_object(1, 0), on_object(1, 100), on_object(1, 200), on_object(2, 400)};
    const std::vector<Score> s = {scored(9), scored(8), scored(7), scored(1)};
    const auto best = select_best(c, s, kSimilarity, 1, 3);
    ASSERT_EQ(best.size(), 3u);
    EXPECT_DOUBLE_EQ(best[0].score, 9);
    EXPECT_DOUBLE_EQ(best[1].score, 8);
    EXPECT_DOUBLE_EQ(best[2].score, 1);
}

TEST(SelectBest, SimilarCandidatesAreNotPickedTwice) {
    const std::vector<Candidate> c = {on_object(1, 0), on_object(1, 1), on_object(1, 0, M_PI / 2)};
    const std::vector<Score> s = {scored(9), scored(8), scored(7)};
    const auto best = select_best(c, s, kSimilarity, 2, 6);
    ASSERT_EQ(best.size(), 2u);
    EXPECT_DOUBLE_EQ(best[0].angle, 0.0);
    EXPECT_DOUBLE_EQ(best[1].angle, M_PI / 2);
}

TEST(SelectBest, ReturnsFewerWhenThereAreFewerCandidates) {
    EXPECT_TRUE(select_best({}, {}, kSimilarity, 2, 6).empty());
}

TEST(SelectBest, RejectsANonPositiveNBestNamingTheArgument) {
    try {
        select_best({}, {}, kSimilarity, 2, 0);
        FAIL() << "no exception";
    } catch (const std::invalid_argument& e) {
        EXPECT_NE(std::string(e.what()).find("n_best"), std::string::npos);
    }
}

TEST(SelectBest, RejectsScoresOfAnotherLength) {
    EXPECT_THROW(select_best({on_object(1, 0)}, {}, kSimilarity, 2, 6), std::invalid_argument);
}

TEST(SelectBest, RejectsANaNScoreNamingIt) {
    std::vector<Candidate> candidates;
    std::vector<Score> scores;
    for (int i = 0; i < 40; ++i) {
        candidates.push_back(on_object(1 + i % 3, 20.0 * i));
        scores.push_back(scored(i % 5));
    }
    scores[17].score = std::nan("");
    try {
        select_best(candidates, scores, kSimilarity, 2, 6);
        FAIL() << "no exception";
    } catch (const std::invalid_argument& e) {
        EXPECT_NE(std::string(e.what()).find("score 17 is NaN"), std::string::npos) << e.what();
    }
}

TEST(SelectBest, EqualScoresKeepTheCandidatesOrder) {
    // Ten candidates far apart on one object, all scored 3: the first three in order.
    std::vector<Candidate> candidates;
    for (int i = 0; i < 10; ++i) candidates.push_back(on_object(1, 100.0 * i));
    const std::vector<Score> scores(10, scored(3.0));
    const auto best = select_best(candidates, scores, kSimilarity, 3, 3);
    ASSERT_EQ(best.size(), 3u);
    for (int i = 0; i < 3; ++i) EXPECT_EQ(best[static_cast<std::size_t>(i)].center.x(), 100.0 * i);
}
