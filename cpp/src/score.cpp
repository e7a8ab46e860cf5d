#include "graspfind/score.hpp"

#include "graspfind/depth.hpp"
#include "graspfind/spatial_hash.hpp"

#include "cpu.hpp"
#include "statistics.hpp"
#include "kernels/score_avx2.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

namespace graspfind {
namespace {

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
    s.alternate_radius_px = config.finger_pad_width_px;
    if (camera && !candidates.empty()) {
        std::vector<double> depths;
        depths.reserve(candidates.size());
        for (const Candidate& c : candidates) depths.push_back(c.depth);
        const double median = median_of(depths);
        if (!valid_depth(median)) throw std::invalid_argument("candidates: median depth is not a positive number");
        const double px_per_m = camera->fx / median;
        s.radius_px = config.similarity_radius_m * px_per_m;
        s.width_tolerance_px = config.similarity_width_tolerance_m * px_per_m;
        s.alternate_radius_px = config.finger_pad_width_m * px_per_m;
    }
    return s;
}

namespace {

// What `similar` reads of a candidate.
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

// Candidates one array a field, with each one's support and ranges as they accumulate, so the
// pair loop reads and updates four at once. The order of neighbours does not matter (a count, a
// min and a max), which is what lets the hash equal the brute force exactly. Each array has
// kPadding entries more, so four lanes read from the last candidate stay inside it.
class Packed {
public:
    static constexpr std::size_t kPadding = 3;

    //! The candidates in `order`, then the padding.
    Packed(const std::vector<Candidate>& candidates, const std::vector<std::size_t>& order) {
        for (std::vector<double>* field : {&x, &y, &width, &angle, &jaw_x, &jaw_y, &support, &lo, &hi}) {
            field->reserve(order.size() + kPadding);
        }
        for (const std::size_t i : order) push(candidates[i]);
        for (std::size_t i = 0; i < kPadding; ++i) push(Candidate{});
        arrays_ = {x.data(),     y.data(),       width.data(), angle.data(), jaw_x.data(),
                   jaw_y.data(), support.data(), lo.data(),    hi.data()};
    }
    Packed(const Packed&) = delete;  // arrays_ points into this one's vectors

    bool similar(std::size_t k, std::size_t m, const Similarity& s) const {
        return similar_fields(fields(k), fields(m), s);
    }
    //! Candidate k's support and ranges take in a similar candidate centred at (x, y): its offset
    //! along k's jaw axis, the arithmetic of (other - centre).dot(jaw axis).
    void add(std::size_t k, double other_x, double other_y) {
        support[k] += 1.0;
        const double t = (other_x - x[k]) * jaw_x[k] + (other_y - y[k]) * jaw_y[k];
        lo[k] = std::min(lo[k], t);
        hi[k] = std::max(hi[k], t);
    }
    Score score(std::size_t k, const Similarity& similarity) const {
        Score s;
        s.support = static_cast<int>(support[k]);
        s.balance_px = std::min(-lo[k], hi[k]);
        s.score = s.support + similarity.range_weight * s.balance_px / similarity.radius_px;
        return s;
    }

    //! The arrays as the AVX2 kernel reads them (none grows after construction).
    const kernels::PackedArrays& arrays() const { return arrays_; }

    std::vector<double> x, y, width, angle, jaw_x, jaw_y;
    std::vector<double> support, lo, hi;  // exact counts below 2^53

private:
    kernels::PackedArrays arrays_{};

    SimilarityFields fields(std::size_t k) const { return {x[k], y[k], width[k], angle[k]}; }
    void push(const Candidate& c) {
        x.push_back(c.center.x());
        y.push_back(c.center.y());
        width.push_back(c.width_px);
        angle.push_back(c.angle);
        jaw_x.push_back(std::cos(c.angle));  // in pixels (v down): the jaws close along (sin, -cos)
        jaw_y.push_back(std::sin(c.angle));
        support.push_back(0.0);
        lo.push_back(0.0);
        hi.push_back(0.0);
    }
};

// Tests k against m_begin..m_end - 1 and adds each similar pair to both.
void add_similar_pairs_scalar(Packed& p, std::size_t k, std::size_t m_begin, std::size_t m_end, const Similarity& s) {
    for (std::size_t m = m_begin; m < m_end; ++m) {
        if (!p.similar(k, m, s)) continue;
        p.add(k, p.x[m], p.y[m]);
        p.add(m, p.x[k], p.y[k]);
    }
}

void add_similar_pairs(Packed& p, std::size_t k, std::size_t m_begin, std::size_t m_end, const Similarity& s) {
#ifdef GRASPFIND_AVX2
    if (avx2_enabled()) {
        // The kernel stops at four candidates whose angles need the fmod: those go the scalar way.
        const kernels::SimilarityBounds bounds{s.radius_px, s.width_tolerance_px, s.angle_tolerance};
        std::size_t m = m_begin;
        while ((m = kernels::add_similar_pairs_avx2(p.arrays(), k, m, m_end, bounds)) < m_end) {
            add_similar_pairs_scalar(p, k, m, std::min(m + 4, m_end), s);
            m += 4;
        }
        return;
    }
#endif
    add_similar_pairs_scalar(p, k, m_begin, m_end, s);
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
    // In the hash's cell order, so that a cell's neighbours are read from contiguous memory.
    Packed packed(candidates, order);
    // Similarity is symmetric, so each pair is tested once and counted for both.
    hash.for_each_cell_pair([&](SpatialHash::Run a, SpatialHash::Run b) {
        const bool same_cell = a == b;
        for (std::uint32_t k = a.begin; k < a.end; ++k)
            add_similar_pairs(packed, k, same_cell ? k + 1 : b.begin, b.end, similarity);
    });
    std::vector<Score> scores(candidates.size());
    for (std::size_t k = 0; k < order.size(); ++k) scores[order[k]] = packed.score(k, similarity);
    return scores;
}

std::vector<Score> score_candidates_brute_force(const std::vector<Candidate>& candidates,
                                                const Similarity& similarity) {
    std::vector<std::size_t> as_given(candidates.size());
    std::iota(as_given.begin(), as_given.end(), std::size_t{0});
    Packed packed(candidates, as_given);
    std::vector<Score> scores;
    scores.reserve(candidates.size());
    for (std::size_t i = 0; i < candidates.size(); ++i) {
        for (std::size_t j = 0; j < candidates.size(); ++j) {
            if (j != i && packed.similar(i, j, similarity)) packed.add(i, packed.x[j], packed.y[j]);
        }
        scores.push_back(packed.score(i, similarity));
    }
    return scores;
}

}  // namespace graspfind
