// A uniform grid over 2-D points, hashed by cell, for fixed-radius neighbour queries in
// roughly linear total time (as KISS-ICP's voxel hash, in 2-D). Points are sorted by cell once;
// each occupied cell maps to its run of point indices.
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <cstdint>
#include <unordered_map>
#include <vector>

namespace graspfind {

class SpatialHash {
public:
    // Cells are slightly larger than `radius`, so two points within `radius` of each other
    // always fall in the same or adjacent cells, whatever floating-point rounding does at a
    // cell border.
    SpatialHash(const std::vector<Eigen::Vector2d>& points, double radius);

    // Calls visit(j) for every point j in the 3x3 cells around point i, i itself included.
    // A superset of the points within `radius` of point i: the caller tests the distance.
    template <typename Visit>
    void for_each_near(std::size_t i, Visit&& visit) const {
        const Cell home = cells_[i];
        for (std::int64_t dy = -1; dy <= 1; ++dy) {
            for (std::int64_t dx = -1; dx <= 1; ++dx) {
                const auto it = runs_.find(key({home.x + dx, home.y + dy}));
                if (it == runs_.end()) continue;
                for (std::uint32_t k = it->second.begin; k < it->second.end; ++k) visit(order_[k]);
            }
        }
    }

    // Cell by cell, the same neighbourhoods without a lookup per point: calls
    // visit(members, neighbours, count) once per occupied cell, `members` the cell's run of
    // positions in order(), neighbours[0..count) the runs of the occupied cells among the 3x3
    // around it, itself included.
    struct Run {
        std::uint32_t begin, end;
    };
    template <typename Visit>
    void for_each_cell(Visit&& visit) const {
        Run neighbours[9];
        for (const auto& [key, members] : runs_) {
            const Cell home = cells_[order_[members.begin]];
            int count = 0;
            for (std::int64_t dy = -1; dy <= 1; ++dy) {
                for (std::int64_t dx = -1; dx <= 1; ++dx) {
                    const auto it = runs_.find(this->key({home.x + dx, home.y + dy}));
                    if (it != runs_.end()) neighbours[count++] = it->second;
                }
            }
            visit(members, static_cast<const Run*>(neighbours), count);
        }
    }
    //! Point indices sorted by cell: a Run's positions index this.
    const std::vector<std::size_t>& order() const { return order_; }

    std::size_t occupied_cells() const { return runs_.size(); }

private:
    struct Cell {
        std::int64_t x, y;
    };
    static std::uint64_t key(Cell cell) {
        // Cells of points inside +-2^31 cells pack without collision.
        return (static_cast<std::uint64_t>(cell.x) << 32) ^ (static_cast<std::uint64_t>(cell.y) & 0xffffffffu);
    }

    std::vector<Cell> cells_;         //!< the cell of each point
    std::vector<std::size_t> order_;  //!< point indices sorted by cell
    std::unordered_map<std::uint64_t, Run> runs_;
};

}  // namespace graspfind
