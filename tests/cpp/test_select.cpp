#include "graspfind/select.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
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

const Similarity kSimilarity{5.0, 0.2, 8.0, 1.0};  // no alternates
// The same, with alternates farther than 2 px (a pad's width) from every grasp listed.
const Similarity kWithAlternates{5.0, 0.2, 8.0, 1.0, 2.0};

std::vector<double> us_of(const std::vector<Grasp>& grasps) {
    std::vector<double> us;
    for (const Grasp& g : grasps) us.push_back(g.center.x());
    return us;
}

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

TEST(SelectBest, WhereTooFewAreApartAlternatesAPadsWidthApartFillThePlacesAfterThem) {
    // Object 1's candidates all lie within one similarity radius (5 px) of its best; object 2 has
    // one weak one. Two grasps are apart; the places left go to object 1's alternates, each more
    // than 2 px from every grasp listed, after object 2's though they score higher.
    const std::vector<Candidate> c = {on_object(1, 0), on_object(1, 1),   on_object(1, 2.5),
                                      on_object(1, 3), on_object(1, 5.0), on_object(2, 100)};
    const std::vector<Score> s = {scored(9), scored(8), scored(7), scored(6), scored(5), scored(1)};
    EXPECT_EQ(us_of(select_best(c, s, kWithAlternates, 2, 6)), (std::vector<double>{0, 100, 2.5, 5}));
    EXPECT_EQ(us_of(select_best(c, s, kWithAlternates, 2, 3)), (std::vector<double>{0, 100, 2.5}));
    EXPECT_EQ(us_of(select_best(c, s, kSimilarity, 2, 6)), (std::vector<double>{0, 100})) << "no alternates";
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

namespace {

// A fit test that fails the candidates whose centre's u is listed, and counts its calls by u.
struct FailAt {
    std::vector<double> failing_u;
    std::map<double, int> calls;
    FitTest test() {
        return [this](Grasp& g) {
            ++calls[g.center.x()];
            g.clearance_passed = std::find(failing_u.begin(), failing_u.end(), g.center.x()) == failing_u.end();
            return g.clearance_passed;
        };
    }
};

}  // namespace

TEST(SelectFitting, AGraspThatDoesNotFitGivesItsObjectsQuotaAndPlaceToTheNextThatDoes) {
    // Object 1's best does not fit: its third candidate takes the quota place, before object 2's.
    const std::vector<Candidate> c = {on_object(1, 0), on_object(1, 100), on_object(1, 200), on_object(2, 400),
                                      on_object(2, 500)};
    const std::vector<Score> s = {scored(90), scored(80), scored(70), scored(60), scored(50)};
    FailAt fail{{0.0}, {}};
    const auto best = select_fitting(c, s, kSimilarity, 2, 4, fail.test());
    ASSERT_EQ(best.size(), 4u);
    const std::vector<double> expected_u = {100, 200, 400, 500};
    for (std::size_t i = 0; i < best.size(); ++i) {
        EXPECT_EQ(best[i].center.x(), expected_u[i]) << i;
        EXPECT_TRUE(best[i].clearance_passed) << i;
    }
    // By score alone the one that does not fit would have been first.
    EXPECT_EQ(select_best(c, s, kSimilarity, 2, 4)[0].center.x(), 0.0);
}

TEST(SelectFitting, TestsEachCandidateOnceAndOnlyThoseAboutToBeChosen) {
    // Six far-apart candidates on one object and a similar twin of the best: four places.
    std::vector<Candidate> c;
    for (int i = 0; i < 6; ++i) c.push_back(on_object(1, 100.0 * i));
    c.push_back(on_object(1, 1.0));  // similar to the best, which fits: suppressed, never tested
    std::vector<Score> s;
    for (int i = 0; i < 6; ++i) s.push_back(scored(60 - i));
    s.push_back(scored(59.5));
    FailAt fail{{100.0}, {}};
    const auto best = select_fitting(c, s, kSimilarity, 2, 4, fail.test());
    ASSERT_EQ(best.size(), 4u);
    EXPECT_EQ(fail.calls.count(1.0), 0u) << "the suppressed twin was tested";
    EXPECT_EQ(fail.calls.count(500.0), 0u) << "a candidate past the last place was tested";
    for (const auto& [u, n] : fail.calls) EXPECT_EQ(n, 1) << "candidate at u = " << u << " tested " << n << " times";
    EXPECT_EQ(fail.calls.size(), 5u);  // 0, 100 (fails), 200, 300, 400
}

TEST(SelectFitting, OneThatDoesNotFitSuppressesNothing) {
    // The best does not fit; its similar twin does, and is chosen.
    const std::vector<Candidate> c = {on_object(1, 0), on_object(1, 1)};
    const std::vector<Score> s = {scored(9), scored(8)};
    FailAt fail{{0.0}, {}};
    const auto best = select_fitting(c, s, kSimilarity, 2, 1, fail.test());
    ASSERT_EQ(best.size(), 1u);
    EXPECT_EQ(best[0].center.x(), 1.0);
}

TEST(SelectFitting, WhereTooFewFitThoseThatDoNotFillTheRestByScoreApartFromTheChosen) {
    // Four candidates: one fits; of the three that do not, the one similar to it is left out.
    const std::vector<Candidate> c = {on_object(1, 0), on_object(1, 100), on_object(1, 101), on_object(2, 300)};
    const std::vector<Score> s = {scored(9), scored(8), scored(7), scored(6)};
    FailAt fail{{0.0, 101.0, 300.0}, {}};
    const auto best = select_fitting(c, s, kSimilarity, 2, 6, fail.test());
    ASSERT_EQ(best.size(), 3u);
    EXPECT_EQ(best[0].center.x(), 100.0);
    EXPECT_TRUE(best[0].clearance_passed);
    EXPECT_EQ(best[1].center.x(), 0.0);
    EXPECT_FALSE(best[1].clearance_passed);
    EXPECT_EQ(best[2].center.x(), 300.0);
    EXPECT_FALSE(best[2].clearance_passed);
}

TEST(SelectFitting, WithEveryCandidateFittingItIsSelectBest) {
    std::vector<Candidate> candidates;
    std::vector<Score> scores;
    for (int i = 0; i < 40; ++i) {
        candidates.push_back(on_object(1 + i % 3, 7.0 * i, (i % 4) * 0.4));
        scores.push_back(scored((i * 37) % 11));
    }
    FailAt none{{}, {}};
    const auto fitting = select_fitting(candidates, scores, kSimilarity, 2, 8, none.test());
    const auto best = select_best(candidates, scores, kSimilarity, 2, 8);
    ASSERT_EQ(fitting.size(), best.size());
    for (std::size_t i = 0; i < best.size(); ++i) {
        EXPECT_EQ(fitting[i].center, best[i].center) << i;
        EXPECT_EQ(fitting[i].angle, best[i].angle) << i;
    }
}

TEST(SelectFitting, AnAlternateIsTestedAndOneThatDoesNotFitTakesNoPlace) {
    const std::vector<Candidate> c = {on_object(1, 0), on_object(1, 2.5), on_object(1, 5.0)};
    const std::vector<Score> s = {scored(9), scored(8), scored(7)};
    FailAt fail{{2.5}, {}};
    const auto best = select_fitting(c, s, kWithAlternates, 2, 3, fail.test());
    EXPECT_EQ(us_of(best), (std::vector<double>{0, 5}));  // 2.5 is similar to 0: no place for it
    for (const auto& [u, n] : fail.calls) EXPECT_EQ(n, 1) << "candidate at u = " << u << " tested " << n << " times";
    EXPECT_EQ(fail.calls.size(), 3u);
}

TEST(SelectFitting, GivesUpOnAGraspAfterEightSimilarOnesDoNotFit) {
    // Twelve similar candidates that all fail, and one far away that fits: eight of the twelve are
    // tested, the far one chosen, and one of those set aside fills a place, the others being similar to it.
    std::vector<Candidate> c;
    for (int i = 0; i < 12; ++i) c.push_back(on_object(1, 0.25 * i));
    c.push_back(on_object(2, 300));
    std::vector<Score> s;
    std::vector<double> failing;
    for (int i = 0; i < 12; ++i) failing.push_back(0.25 * i);
    for (int i = 0; i < 13; ++i) s.push_back(scored(70 - i));
    for (const Similarity& similarity : {kSimilarity, kWithAlternates}) {  // no alternate beside them either
        FailAt fail{failing, {}};
        const auto best = select_fitting(c, s, similarity, 2, 6, fail.test());
        EXPECT_EQ(fail.calls.size(), 9u);  // 0 to 1.75 and the far one
        EXPECT_EQ(fail.calls.count(2.0), 0u);
        ASSERT_EQ(best.size(), 2u);
        EXPECT_EQ(best[0].center.x(), 300.0);
        EXPECT_TRUE(best[0].clearance_passed);
        EXPECT_EQ(best[1].center.x(), 0.0);  // the best of those set aside
        EXPECT_FALSE(best[1].clearance_passed);
    }
}

TEST(SelectFitting, StopsTestingAfterEightSetAsidePerPlace) {
    // A hundred far-apart candidates, none of which fits, for two places: sixteen are tested, and
    // the best two of them fill the places.
    std::vector<Candidate> c;
    std::vector<Score> s;
    std::vector<double> failing;
    for (int i = 0; i < 100; ++i) {
        c.push_back(on_object(1 + i % 7, 100.0 * i));
        s.push_back(scored(1000 - i));
        failing.push_back(100.0 * i);
    }
    FailAt fail{failing, {}};
    const auto best = select_fitting(c, s, kSimilarity, 2, 2, fail.test());
    EXPECT_EQ(fail.calls.size(), 16u);
    ASSERT_EQ(best.size(), 2u);
    EXPECT_EQ(best[0].center.x(), 0.0);
    EXPECT_EQ(best[1].center.x(), 100.0);
    EXPECT_FALSE(best[0].clearance_passed);
}
