// The search's walk across a surface, from an edge pixel inward until the surface falls away:
// step k reads the depth at (c + su k, r + sv k) rounded and tests it against the line fitted,
// in inverse depth against the distance s = k step_px walked, to the depths walked so far
// (planes are affine in inverse depth along an image line, so a flat face gives a line). Its
// own unit because it is the search's innermost loop: a scalar path, and an AVX2 path four steps
// at a time that gives the same bits.
#pragma once

#include "graspfind/depth.hpp"
#include "graspfind/types.hpp"

namespace graspfind {

// std::lround (halves away from zero) without the libm call the walk would make twice a step:
// the truncation and the fraction x - trunc(x) are exact for |x| < 2^31. No branch: along a slanted
// walk the fraction is as likely above a half as below (callgrind counted 7k mispredictions a
// cluttered frame from the branching form).
inline int round_to_int(double x) {
    const int i = static_cast<int>(x);
    const double fraction = x - static_cast<double>(i);
    return i + static_cast<int>(fraction >= 0.5) - static_cast<int>(fraction <= -0.5);
}

// The pixel `offset` pixels from the pixel `origin` along one axis: the offset rounded, then added,
// so that a mirrored frame's walk visits the mirrored pixels (round_to_int(origin + offset) sends a
// half-pixel offset up on both sides of a mirror: +0.5 and -0.5 from the same column differ).
inline int pixel_at(int origin, double offset) {
    return origin + round_to_int(offset);
}

// The search's near-side rule: whether within two pixels of (r, c) along (step_u, step_v) (one of
// them +-1; pixel_at's rounding) a valid depth lies farther than z by more than tolerance_m, so
// that (r, c), at depth z, lies on the near side of a step. Looks no further than the image.
inline bool falls_away_within_two(const DepthView& depth, int r, int c, double step_u, double step_v, double z,
                                  double tolerance_m) {
    for (int k = 1; k <= 2; ++k) {
        const int u = pixel_at(c, k * step_u), v = pixel_at(r, k * step_v);
        if (u < 0 || v < 0 || u >= depth.cols || v >= depth.rows) return false;
        const double beyond = depth.at(v, u);
        if (valid_depth(beyond) && beyond - z > tolerance_m) return true;
    }
    return false;
}

// A walk from the edge pixel (r, c) at depth z1. One of su, sv is exactly +-1 (a direction over
// its larger magnitude): that axis moves one whole pixel a step, and step_px is the length of a
// step in pixels. Steps run from 1 to max_steps + 1: the last only to see the surface end.
struct Walk {
    int r = 0, c = 0;
    double su = 0.0, sv = 0.0;
    double step_px = 1.0;
    int max_steps = 0;
    double z1 = 0.0;
    double tolerance_m = 0.0;  //!< how far a depth may lie off the fitted line and still be on the surface
    //! The pixel of step k (k = 0 is (r, c)).
    int u_at(int k) const { return pixel_at(c, su * k); }
    int v_at(int k) const { return pixel_at(r, sv * k); }
};

// Where a walk left the surface: step k at (u, v), the last pixel on it (last_u, last_v).
struct Fall {
    int k = 0, u = 0, v = 0, last_u = 0, last_v = 0;
};

// How a walk ended: `fell` where the surface falls away behind the fitted line, more than
// tolerance_m beyond it (`fell` says where); else where it met a hole (invalid depth), the
// image's outer one-pixel border, something in front of the line, or no fall within max_steps.
enum class WalkEnd { fell, hole, border, in_front, too_long };

WalkEnd walk_until_fall(const DepthView& depth, const Walk& walk, Fall& fell);

}  // namespace graspfind
