// A uniform grid over 2-D points, hashed by cell, for fixed-radius neighbour queries in
// roughly linear total time (as KISS-ICP's voxel hash, in 2-D). Points are grouped by cell once,
// by counting (linear; only the occupied cells are sorted, by key, not the points, whose
// compares were a comparison sort's unpredictable branches); each occupied cell maps to its run
// of point indices through an open-addressing table (linear probing, at most half full: no
// allocation per cell).
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <cstdint>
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
                const Run* run = find(key({home.x + dx, home.y + dy}));
                if (run == nullptr) continue;
                for (std::uint32_t k = run->begin; k < run->end; ++k) visit(order_[k]);
            }
        }
    }

    // Each pair of points in the same or adjacent cells once, without a lookup per point: calls
    // visit(a, b) with `a` an occupied cell's run of positions in order() and `b` the run of a
    // itself and of each occupied cell among the four of its eight neighbours that come after it
    // ((+1, 0), (-1, +1), (0, +1), (+1, +1)). Where b is a itself the caller takes each pair
    // once (positions k < m); for a symmetric relation, half the tests of visiting every point's
    // neighbourhood.
    struct Run {
        std::uint32_t begin, end;
        bool operator==(const Run& other) const { return begin == other.begin && end == other.end; }
    };
    template <typename Visit>
    void for_each_cell_pair(Visit&& visit) const {
        static constexpr std::int64_t kAfter[4][2] = {{1, 0}, {-1, 1}, {0, 1}, {1, 1}};
        for (const Run& members : runs_) {
            visit(members, members);
            const Cell home = cells_[order_[members.begin]];
            for (const auto& [dx, dy] : kAfter) {
                if (const Run* run = find(key({home.x + dx, home.y + dy}))) visit(members, *run);
            }
        }
    }
    //! Point indices sorted by cell (by key), and within a cell by index: a Run's positions index this.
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

    struct Slot {
        std::uint64_t key = 0;
        std::uint32_t cell = 0;  //!< 1 + the cell's index in runs_; 0: an empty slot
    };
    std::size_t slot_of(std::uint64_t k) const { return static_cast<std::size_t>((k * 0x9E3779B97F4A7C15u) >> shift_); }
    //! The slot of key k: its cell's, or the empty one where it would go.
    std::size_t probe(std::uint64_t k) const {
        std::size_t i = slot_of(k);
        while (slots_[i].cell != 0 && slots_[i].key != k) i = (i + 1) & (slots_.size() - 1);
        return i;
    }
    //! The run of the cell with key k, or null where no point lies.
    const Run* find(std::uint64_t k) const {
        const Slot& slot = slots_[probe(k)];
        return slot.cell == 0 ? nullptr : &runs_[slot.cell - 1];
    }

    std::vector<Cell> cells_;         //!< the cell of each point
    std::vector<std::size_t> order_;  //!< point indices sorted by cell
    std::vector<Run> runs_;           //!< each occupied cell's run, in key order
    std::vector<Slot> slots_;         //!< the table: a power of two, at least twice the cells
    int shift_ = 63;                  //!< 64 - log2(slots_.size())
};

}  // namespace graspfind
