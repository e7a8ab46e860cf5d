#include "graspfind/spatial_hash.hpp"

#include <algorithm>
#include <numeric>
#include <stdexcept>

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
    order_.resize(points.size());
    std::iota(order_.begin(), order_.end(), std::size_t{0});
    std::stable_sort(order_.begin(), order_.end(),
                     [&](std::size_t a, std::size_t b) { return key(cells_[a]) < key(cells_[b]); });
    runs_.reserve(points.size());
    for (std::size_t k = 0; k < order_.size();) {
        const std::uint64_t cell = key(cells_[order_[k]]);
        std::size_t end = k + 1;
        while (end < order_.size() && key(cells_[order_[end]]) == cell) ++end;
        runs_.emplace(cell, Run{static_cast<std::uint32_t>(k), static_cast<std::uint32_t>(end)});
        k = end;
    }
}

}  // namespace graspfind
