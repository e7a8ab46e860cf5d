#include "graspfind/score.hpp"

#include "graspfind/gradient.hpp"
#include "graspfind/spatial_hash.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace graspfind {
namespace {

// Accumulates one candidate's support and ranges; the order of neighbours does not matter
// (a count, a min and a max), which is what lets the hash equal the brute force exactly.
class Accumulator {
public:
    explicit Accumulator(const Candidate& self)
        : center_(self.center), jaw_axis_(std::cos(self.angle), std::sin(self.angle)) {}

    void add(const Candidate& other) { add(other.center.x(), other.center.y()); }
    //! The other's centre (x, y); the arithmetic of (other - centre).dot(jaw axis).
    void add(double x, double y) {
        ++support_;
        const double t = (x - center_.x()) * jaw_axis_.x() + (y - center_.y()) * jaw_axis_.y();
        lo_ = std::min(lo_, t);
        hi_ = std::max(hi_, t);
    }

    Score score(const Similarity& similarity) const {
        Score s;
        s.support = support_;
        s.balance_px = std::min(-lo_, hi_);
        s.score = support_ + similarity.range_weight * s.balance_px / similarity.radius_px;
        return s;
    }

private:
    Eigen::Vector2d center_;
    Eigen::Vector2d jaw_axis_;  // in pixels (v down): the jaws close along (sin, -cos)
    int support_ = 0;
    double lo_ = 0.0, hi_ = 0.0;
};

double angle_difference_mod_pi(double a, double b) {
    // Angles in [0, pi), as the search gives them, differ by less than pi, where fmod is the
    // identity: the libm call (a third of scoring's time) is only for angles given from outside.
    const double difference = std::abs(a - b);
    const double d = difference < M_PI ? difference : std::fmod(difference, M_PI);
    return std::min(d, M_PI - d);
}

}  // namespace

Similarity similarity_for(const std::vector<Candidate>& candidates, const std::optional<Camera>& camera,
                          const Config& config) {
    Similarity s;
    s.angle_tolerance = config.similarity_angle_tolerance;
    s.range_weight = config.range_weight;
    s.radius_px = config.similarity_radius_px;
    s.width_tolerance_px = config.similarity_width_tolerance_px;
    if (camera && !candidates.empty()) {
        std::vector<double> depths;
        depths.reserve(candidates.size());
        for (const Candidate& c : candidates) depths.push_back(c.depth);
        const auto middle = depths.begin() + static_cast<std::ptrdiff_t>(depths.size() / 2);
        std::nth_element(depths.begin(), middle, depths.end());
        if (!valid_depth(*middle)) throw std::invalid_argument("candidates: median depth is not a positive number");
        const double px_per_m = camera->fx / *middle;
        s.radius_px = config.similarity_radius_m * px_per_m;
        s.width_tolerance_px = config.similarity_width_tolerance_m * px_per_m;
    }
    return s;
}

namespace {

// What `similar` reads of a candidate, gathered in the hash's cell order, so that a cell's
// neighbours are read from contiguous memory.
struct SimilarityFields {
    double x, y, width, angle;
};

SimilarityFields fields_of(const Candidate& c) {
    return {c.center.x(), c.center.y(), c.width_px, c.angle};
}

// The one definition of similarity: the squared distance is (a - b).squaredNorm()'s arithmetic.
inline bool similar_fields(const SimilarityFields& a, const SimilarityFields& b, const Similarity& s) {
    const double dx = a.x - b.x, dy = a.y - b.y;
    return dx * dx + dy * dy <= s.radius_px * s.radius_px && std::abs(a.width - b.width) <= s.width_tolerance_px &&
           angle_difference_mod_pi(a.angle, b.angle) <= s.angle_tolerance;
}

}  // namespace

bool similar(const Candidate& a, const Candidate& b, const Similarity& s) {
    return similar_fields(fields_of(a), fields_of(b), s);
}

std::vector<Score> score_candidates(const std::vector<Candidate>& candidates, const Similarity& similarity) {
    std::vector<Eigen::Vector2d> centers;
    centers.reserve(candidates.size());
    for (const Candidate& c : candidates) centers.push_back(c.center);
    const SpatialHash hash(centers, similarity.radius_px);
    const std::vector<std::size_t>& order = hash.order();
    std::vector<SimilarityFields> packed;
    packed.reserve(order.size());
    for (const std::size_t i : order) packed.push_back(fields_of(candidates[i]));
    // Similarity is symmetric, so each pair is tested once and counted for both.
    std::vector<Accumulator> accumulators;
    accumulators.reserve(order.size());
    for (const std::size_t i : order) accumulators.emplace_back(candidates[i]);
    hash.for_each_cell_pair([&](SpatialHash::Run a, SpatialHash::Run b) {
        const bool same_cell = a == b;
        for (std::uint32_t k = a.begin; k < a.end; ++k) {
            for (std::uint32_t m = same_cell ? k + 1 : b.begin; m < b.end; ++m) {
                if (!similar_fields(packed[k], packed[m], similarity)) continue;
                accumulators[k].add(packed[m].x, packed[m].y);
                accumulators[m].add(packed[k].x, packed[k].y);
            }
        }
    });
    std::vector<Score> scores(candidates.size());
    for (std::size_t k = 0; k < order.size(); ++k) scores[order[k]] = accumulators[k].score(similarity);
    return scores;
}

std::vector<Score> score_candidates_brute_force(const std::vector<Candidate>& candidates,
                                                const Similarity& similarity) {
    std::vector<Score> scores;
    scores.reserve(candidates.size());
    for (std::size_t i = 0; i < candidates.size(); ++i) {
        Accumulator acc(candidates[i]);
        for (std::size_t j = 0; j < candidates.size(); ++j) {
            if (j != i && similar(candidates[i], candidates[j], similarity)) acc.add(candidates[j]);
        }
        scores.push_back(acc.score(similarity));
    }
    return scores;
}

}  // namespace graspfind
