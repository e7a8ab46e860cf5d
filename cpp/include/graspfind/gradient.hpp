// Stage 1: the depth image's gradient, as in the report.
#pragma once

#include "graspfind/types.hpp"

#include <opencv2/core.hpp>

#include <algorithm>
#include <cstdint>
#include <vector>

namespace graspfind {

struct Gradient {
    cv::Mat1f gx;         //!< d depth / d x, metres per pixel, right positive
    cv::Mat1f gy;         //!< d depth / d y, metres per pixel, up positive
    cv::Mat1f magnitude;  //!< hypot(gx, gy); 0 where no gradient is defined
    cv::Mat1f direction;  //!< atan2(gy, gx) in (-pi, pi]; empty unless asked for
};

// Central differences with the report's signs (right and up positive):
//   gx = (d[y][x+1] - d[y][x-1]) / 2,   gy = (d[y-1][x] - d[y+1][x]) / 2
// magnitude = hypot(gx, gy), direction = atan2(gy, gx).
// A pixel whose stencil touches an invalid depth (0, NaN, inf, < 0) or the image border gets
// gx = gy = magnitude = direction = 0, so it can never become an edge.
// The search needs the direction only at edge pixels, so `with_direction = false` skips the
// per-pixel atan2 and leaves `direction` empty.
Gradient depth_gradient(const DepthView& depth, bool with_direction = true);

// The same into `out`, reusing its planes' buffers when their size already matches (a caller
// that keeps one Gradient across frames of one size allocates nothing after the first).
// The planes are overwritten in place, so `out` must not share them with anything still read.
void depth_gradient(const DepthView& depth, Gradient& out, bool with_direction = true);

// The edge pixels: exactly the interior pixels (not on the image border, where the magnitude is
// 0 by definition) where depth_gradient's magnitude is at least `threshold`, as linear indices
// r * cols + c in raster order, into `out` (cleared first). No plane is written:
// one pass over the depth discards, eight pixels at a time, every pixel whose squared central
// differences fall short of the threshold by more than their rounding can explain, and only the
// rest (the edges and a few near them) get the exact arithmetic.
void find_edges(const DepthView& depth, float threshold, std::vector<int>& out);

// How far beside an edge pixel keep_steps reads the surface's own slope: past a step that a
// sensor blends over two pixels (blend_px_for), so the slope read is the surface's, not the step's.
constexpr int kSlopeOffsetPx = 5;

// Keeps the edge pixels (find_edges' list, in place, order kept) that are steps, not slopes. A
// surface seen at a grazing angle, such as a table 60-70 degrees off the optical axis, has a
// gradient above any fixed threshold on thousands of pixels with no step among them. An edge
// pixel stays where its gradient exceeds the surface's own slope beside it by `threshold`: per
// axis, the slope is the smaller of the central differences kSlopeOffsetPx before and after it
// that can be read (off the image or beside a missing reading one cannot: the other decides, and
// with neither the edge stays), one pointing the other way counting 0. So a step between two
// slopes, or between a slope and a flat face, or beside a hole, stays; a plane does not.
// On a sensor's frame the step must also exceed kEdgeNoiseSigmas times the noise at the pixel's
// own depth, noise_sigma_1m * z^2 (NoiseEstimate's model): the frame's threshold holds its noise
// at the median depth, and a table receding to twice that depth has four times the noise there,
// whose single-pixel gradients then pass a threshold set for the middle of the frame.
constexpr double kEdgeNoiseSigmas = 3.0;
void keep_steps(const DepthView& depth, float threshold, std::vector<int>& edges, double noise_sigma_1m = 0.0);

// A sensor's filter can spread a step over several pixels (the RealSense SDK's spatial filter
// turns a block's 30 mm step into a ramp of 1-7 mm a pixel over eight), whose central differences
// then all fall short of the threshold. Adds to `edges` (sorted on return) the pixels where half
// the depth's rise over +-kBlendedStepHalfSpanPx passes keep_steps' floor (the threshold and the
// noise at the pixel's depth) once the steeper of the surfaces beside it, read
// 2 kBlendedStepHalfSpanPx before and after at the same span, is taken off, at the ridge of that
// rise along its direction, and not within kBlendedStepHalfSpanPx of an edge already in `edges`
// along that direction. A step blended over up to 2 kBlendedStepHalfSpanPx - 1 pixels
// gives half its height there, as a sharp one does in its central difference; the noise on the
// difference is the same.
constexpr int kBlendedStepHalfSpanPx = 4;
void add_blended_steps(const DepthView& depth, float threshold, double noise_sigma_1m, std::vector<int>& edges);

// Keeps the edge pixels (in place, order kept) whose gradient is no smaller than their two
// neighbours' across the edge (along the gradient, to the nearest of eight directions): one pixel
// a step, or two where they tie. A sensor that blends a step over two or three pixels (a stereo
// camera's window, its edge filter) gives an edge band that wide, each of whose pixels started a
// pair of its own, the same pair a pixel apart. A pixel gives way to its farther neighbour only
// where that one could start the pair itself (a pixel or two beyond it lies farther by more than
// flatness_tolerance_m, the search's near-side rule): a sharp step's two pixels tie but for the
// noise, and the near one, the pair's contact, must not be lost to the far one at random.
void keep_ridges(const DepthView& depth, std::vector<int>& edges, double flatness_tolerance_m);

// find_edges, then keep_steps on its list: the edge pixels that are steps, into `out`.
void find_steps(const DepthView& depth, float threshold, double noise_sigma_1m, std::vector<int>& out);

// depth_gradient's gx and gy computed only where they are read: in tiles of kTileRows x
// kTileCols pixels, each the first time a window touching it is required, with depth_gradient's
// own arithmetic, so every value read equals depth_gradient's to the bit. The search reads the
// gradient only near edges, a few percent of the image, and the magnitude not at all (where
// it is at least the threshold is find_edges' list): the magnitude plane stays empty. The planes
// keep their buffers across frames of one size, so a kept GradientTiles allocates nothing after the first.
class GradientTiles {
public:
    // Four rows: the 5 x 5 windows along an edge touch fewer pixels they do not need than with
    // eight (measured: 4 x 16 about 3% faster than 8 x 16 on the cluttered frame).
    static constexpr int kTileRows = 4, kTileCols = 16;

    //! A new frame: no tile computed yet. The depth must outlive the reads.
    void reset(const DepthView& depth);
    //! Computes the tiles the window rows [r0, r1] x columns [c0, c1] (inclusive, clipped to the image) touches.
    void require(int r0, int r1, int c0, int c1) {
        // Inline: the search asks about ten thousand times a frame, nearly always for done tiles.
        r0 = std::max(r0, 0);
        c0 = std::max(c0, 0);
        r1 = std::min(r1, depth_.rows - 1);
        c1 = std::min(c1, depth_.cols - 1);
        if (r0 > r1 || c0 > c1) return;
        // The search's windows (at most kTileRows + 1 by kTileCols + 1) span at most 2 x 2 tiles:
        // their four flags are read with no branch on how many tiles there are (repeats where
        // one), which was a misprediction a call.
        const int tr0 = r0 / kTileRows, tr1 = r1 / kTileRows, tc0 = c0 / kTileCols, tc1 = c1 / kTileCols;
        if (tr1 - tr0 <= 1 && tc1 - tc0 <= 1) {
            const std::uint8_t *top = done_.data() + tile(tr0, 0), *bottom = done_.data() + tile(tr1, 0);
            if ((top[tc0] & top[tc1] & bottom[tc0] & bottom[tc1]) != 0) return;
        }
        for (int tr = tr0; tr <= tr1; ++tr) {
            for (int tc = tc0; tc <= tc1; ++tc) {
                if (!done_[tile(tr, tc)]) compute_tile(tr, tc);
            }
        }
    }
    //! The planes gx and gy: only values inside required windows are meaningful.
    const Gradient& planes() const { return planes_; }

    // The exponent fields (a float's bits & 0x7F800000) of the nonzero values of gx and gy over
    // the tiles a required window touches: a superset of the window, kept as each tile is
    // computed, so a reader can tell in a few compares how far the window's values spread in
    // magnitude. `unusual`: some value there is subnormal, infinite or NaN.
    struct ExponentRange {
        std::uint32_t largest = 0;             //!< 0 where every value is zero
        std::uint32_t smallest = 0xFFFFFFFFu;  //!< over the nonzero, non-subnormal values
        bool unusual = false;
        void add(const ExponentRange& other) {
            largest = std::max(largest, other.largest);
            smallest = std::min(smallest, other.smallest);
            unusual = unusual | other.unusual;  // no branch
        }
    };
    //! Over the tiles the window rows [r0, r1] x columns [c0, c1] (inside the image, required) touches.
    ExponentRange exponent_range(int r0, int r1, int c0, int c1) const {
        const int tr0 = r0 / kTileRows, tr1 = r1 / kTileRows, tc0 = c0 / kTileCols, tc1 = c1 / kTileCols;
        ExponentRange range;
        if (tr1 - tr0 <= 1 && tc1 - tc0 <= 1) {  // as in require: 2 x 2 tiles, repeats where one
            const ExponentRange *top = exponents_.data() + tile(tr0, 0), *bottom = exponents_.data() + tile(tr1, 0);
            for (const ExponentRange* t : {top + tc0, top + tc1, bottom + tc0, bottom + tc1}) range.add(*t);
            return range;
        }
        for (int tr = tr0; tr <= tr1; ++tr) {
            for (int tc = tc0; tc <= tc1; ++tc) range.add(exponents_[tile(tr, tc)]);
        }
        return range;
    }

private:
    void compute_tile(int tile_row, int tile_col);
    //! Tile (tr, tc)'s place in done_ and exponents_.
    std::size_t tile(int tr, int tc) const {
        return static_cast<std::size_t>(tr) * static_cast<std::size_t>(tile_cols_) + static_cast<std::size_t>(tc);
    }

    DepthView depth_;
    Gradient planes_;
    int tile_cols_ = 0;  // tiles in a row
    std::vector<std::uint8_t> done_;
    std::vector<ExponentRange> exponents_;  // each computed tile's
};

}  // namespace graspfind
