#include "graspfind/spatial_hash.hpp"

#include <algorithm>
#include <stdexcept>
#include <utility>

namespace graspfind {

SpatialHash::SpatialHash(const std::vector<Eigen::Vector2d>& points, double radius) {
    if (!(radius > 0.0) || !std::isfinite(radius)) {
        throw std::invalid_argument("radius: must be positive and finite");
    }
    if (points.size() >= 0xffffffffu) throw std::invalid_argument("points: too many for the hash");
    const double cell_size = radius * (1.0 + 1e-9) + 1e-12;
    cells_.reserve(points.size());
    for (const Eigen::Vector2d& p : points) {
        if (!p.allFinite()) throw std::invalid_argument("points: a centre is not finite");
        const double cx = std::floor(p.x() / cell_size), cy = std::floor(p.y() / cell_size);
        if (std::abs(cx) > 2e9 || std::abs(cy) > 2e9) throw std::invalid_argument("points: a centre is out of range");
        cells_.push_back({static_cast<std::int64_t>(cx), static_cast<std::int64_t>(cy)});
    }
    // By cell, and within a cell by index (what a stable sort by cell gives), each key computed once.
    std::vector<std::pair<std::uint64_t, std::size_t>> keyed(points.size());
    for (std::size_t i = 0; i < points.size(); ++i) keyed[i] = {key(cells_[i]), i};
    std::sort(keyed.begin(), keyed.end());
    order_.resize(points.size());
    for (std::size_t i = 0; i < keyed.size(); ++i) order_[i] = keyed[i].second;
    runs_.reserve(points.size());
    for (std::size_t k = 0; k < keyed.size();) {
        std::size_t end = k + 1;
        while (end < keyed.size() && keyed[end].first == keyed[k].first) ++end;
        runs_.push_back(Run{static_cast<std::uint32_t>(k), static_cast<std::uint32_t>(end)});
        k = end;
    }
    std::size_t size = 2;
    shift_ = 63;
    while (size < 2 * runs_.size()) {
        size *= 2;
        --shift_;
    }
    slots_.assign(size, Slot{});
    for (const Run& run : runs_) {
        const std::uint64_t k = keyed[run.begin].first;
        std::size_t i = slot_of(k);
        while (slots_[i].run.end != 0) i = (i + 1) & (size - 1);
        slots_[i] = Slot{k, run};
    }
}

}  // namespace graspfind
