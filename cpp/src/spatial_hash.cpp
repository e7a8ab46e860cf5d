#include "graspfind/spatial_hash.hpp"

#include <algorithm>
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
    // A table for the most cells there can be, one a point, at most half full.
    std::size_t size = 2;
    shift_ = 63;
    while (size < 2 * points.size()) {
        size *= 2;
        --shift_;
    }
    slots_.assign(size, Slot{});
    // Each point's cell, numbered in order of first appearance, and how many points each holds.
    std::vector<std::uint32_t> cell_of(points.size());
    runs_.reserve(points.size());
    for (std::size_t i = 0; i < points.size(); ++i) {
        const std::uint64_t k = key(cells_[i]);
        Slot& slot = slots_[probe(k)];
        if (slot.cell == 0) {
            runs_.push_back(Run{0, 0});
            slot = Slot{k, static_cast<std::uint32_t>(runs_.size())};
        }
        cell_of[i] = slot.cell - 1;
        ++runs_[cell_of[i]].end;  // a count until the runs are laid out
    }
    // Runs laid end to end; the points dealt into them in index order.
    std::uint32_t next = 0;
    for (Run& run : runs_) {
        const std::uint32_t count = run.end;
        run = Run{next, next};
        next += count;
    }
    order_.resize(points.size());
    for (std::size_t i = 0; i < points.size(); ++i) order_[runs_[cell_of[i]].end++] = i;
}

}  // namespace graspfind
