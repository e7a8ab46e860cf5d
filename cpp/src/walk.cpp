#include "walk.hpp"

#include "graspfind/depth.hpp"

#include "cpu.hpp"
#include "kernels/walk_avx2.hpp"

#include <cmath>
#include <cstdint>
#include <limits>

namespace graspfind {
namespace {

// Least-squares line w(s) = a + b s through the inverse depths walked so far.
class LineFit {
public:
    void add(double s, double w) {
        n_ += 1.0;
        s_ += s;
        w_ += w;
        ss_ += s * s;
        sw_ += s * w;
    }
    //! The depth the line predicts at s; with a single point, that point's depth.
    double depth_at(double s) const {
        const double det = n_ * ss_ - s_ * s_;
        if (n_ < 2.0 || det <= 0.0) return n_ / w_;
        const double b = (n_ * sw_ - s_ * w_) / det;
        const double a = (w_ - b * s_) / n_;
        return 1.0 / (a + b * s);
    }

private:
    double n_ = 0.0, s_ = 0.0, w_ = 0.0, ss_ = 0.0, sw_ = 0.0;
};

bool interior(int u, int v, int rows, int cols) {
    return u >= 1 && v >= 1 && u + 1 < cols && v + 1 < rows;
}

// The walk a step at a time. `depth_at(v, u)` reads the depth (a pointer read where rows are
// float arrays); where `all_inside`, no step needs the border test.
template <typename DepthAt>
WalkEnd walk_scalar(const Walk& w, int rows, int cols, bool all_inside, Fall& fell, const DepthAt& depth_at) {
    const bool along_u = std::abs(w.su) == 1.0;
    const int du = w.su > 0.0 ? 1 : -1, dv = w.sv > 0.0 ? 1 : -1;
    const auto u_at = [&](int k) { return along_u ? w.c + du * k : pixel_at(w.c, w.su * k); };
    const auto v_at = [&](int k) { return along_u ? pixel_at(w.r, w.sv * k) : w.r + dv * k; };
    LineFit fit;
    fit.add(0.0, 1.0 / w.z1);
    for (int k = 1; k <= w.max_steps + 1; ++k) {
        const int u = u_at(k), v = v_at(k);
        if (!all_inside && !interior(u, v, rows, cols)) return WalkEnd::border;
        const double z = depth_at(v, u);
        if (!valid_depth(z)) return WalkEnd::hole;  // the span would cross a hole
        const double s = k * w.step_px;
        const double predicted = fit.depth_at(s);
        if (std::abs(z - predicted) <= w.tolerance_m) {
            if (k > w.max_steps) return WalkEnd::too_long;  // still on the surface past the maximum opening
            fit.add(s, 1.0 / z);
            continue;
        }
        if (z < predicted) return WalkEnd::in_front;  // something in front of the surface
        // The last pixel on the surface: the step before, or p1 itself.
        fell = {k, u, v, k > 1 ? u_at(k - 1) : w.c, k > 1 ? v_at(k - 1) : w.r};
        return WalkEnd::fell;
    }
    return WalkEnd::too_long;
}

}  // namespace

WalkEnd walk_until_fall(const DepthView& depth, const Walk& walk, Fall& fell) {
    const int rows = depth.rows, cols = depth.cols;
    const auto inside = [&](int k) {
        return interior(pixel_at(walk.c, walk.su * k), pixel_at(walk.r, walk.sv * k), rows, cols);
    };
    // Each coordinate moves one way as k grows (rounding keeps the order), so where the first and
    // the last step are clear of the border, every step between is.
    const bool all_inside = inside(1) && inside(walk.max_steps + 1);
    const bool float_rows = depth.type == DepthType::float32 && depth.rows_contiguous();
#ifdef GRASPFIND_AVX2
    // The gather takes int offsets, in floats, from the data pointer.
    const bool int_offsets = std::abs(static_cast<double>(depth.row_stride) / 4.0 * rows) + cols <
                             static_cast<double>(std::numeric_limits<std::int32_t>::max());
    if (float_rows && all_inside && int_offsets && avx2_enabled()) {
        return std::abs(walk.su) == 1.0 ? kernels::walk_along_u_avx2(depth, walk, fell)
                                        : kernels::walk_along_v_avx2(depth, walk, fell);
    }
#endif
    if (float_rows) {
        return walk_scalar(walk, rows, cols, all_inside, fell,
                           [&](int v, int u) { return static_cast<double>(depth.row<float>(v)[u]); });
    }
    return walk_scalar(walk, rows, cols, all_inside, fell, [&](int v, int u) { return depth.at(v, u); });
}

}  // namespace graspfind
