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
    // The table grows as cells appear, kept at most half full: sized by the cells, not the
    // points, so that a million points in a few thousand cells probe a table that stays in cache.
    slots_.assign(64, Slot{});
    shift_ = 64 - 6;
    std::vector<std::uint64_t> cell_keys;
    std::vector<std::uint32_t> count, cell_of(points.size());
    for (std::size_t i = 0; i < points.size(); ++i) {
        const std::uint64_t k = key(cells_[i]);
        std::size_t at = probe(k);
        if (slots_[at].cell == 0) {
            if (2 * (cell_keys.size() + 1) > slots_.size()) {
                slots_.assign(2 * slots_.size(), Slot{});
                --shift_;
                for (std::uint32_t cell = 0; cell < cell_keys.size(); ++cell) {
                    slots_[probe(cell_keys[cell])] = Slot{cell_keys[cell], cell + 1};
                }
                at = probe(k);
            }
            cell_keys.push_back(k);
            count.push_back(0);
            slots_[at] = Slot{k, static_cast<std::uint32_t>(cell_keys.size())};
        }
        cell_of[i] = slots_[at].cell - 1;
        ++count[cell_of[i]];
    }
    // The cells in key order (a sort of the few cells, not of the points: neighbouring cells'
    // runs then lie near each other), laid end to end; the points dealt into them in index order.
    std::vector<std::pair<std::uint64_t, std::uint32_t>> by_key(count.size());
    for (std::uint32_t cell = 0; cell < count.size(); ++cell) by_key[cell] = {cell_keys[cell], cell};
    std::sort(by_key.begin(), by_key.end());
    std::vector<std::uint32_t> rank(count.size());
    runs_.resize(count.size());
    std::uint32_t next = 0;
    for (std::uint32_t position = 0; position < by_key.size(); ++position) {
        const std::uint32_t cell = by_key[position].second;
        rank[cell] = position;
        runs_[position] = Run{next, next};
        next += count[cell];
        slots_[probe(cell_keys[cell])].cell = position + 1;
    }
    order_.resize(points.size());
    for (std::size_t i = 0; i < points.size(); ++i) order_[runs_[rank[cell_of[i]]].end++] = i;
}

}  // namespace graspfind
