// Depth conditioning for real sensors, before the gradient: the frame's noise estimated from the
// data, the holes real sensors leave beside depth steps filled from the far side, and, where the
// noise would swamp the surface tests, flat regions smoothed away from the edges. A clean frame
// (no holes, no measurable noise) passes through untouched, so its results keep their bits.
//
// Noise model. Triangulating sensors (structured light: Kinect v1, Primesense; active stereo:
// RealSense D400; industrial structured light: PhoXi, Zivid) measure disparity, so their axial
// noise grows with the square of the depth: sigma(z) = sigma_1m * z^2 (Khoshelham and Elberink
// 2012; Nguyen, Izadi and Lovell 2012; Intel's D400 "depth RMS error = z^2 * subpixel / (f *
// baseline)"). In inverse depth w = 1 / z that noise is the same everywhere, sigma_w = sigma_z /
// z^2 = sigma_1m, and a plane is affine in the pixel for any pinhole camera, so sigma_1m is
// estimated from small patches all over the frame: the RMS residual of the plane fitted to each
// patch's inverse depths, and their lower quartile, which the patches on edges and curves (fewer
// than three quarters, even in a small crowded frame) do not move. A patch spans 17 pixels (about a
// centimetre at half a metre): the scale of the surface tests, so waviness that real stereo depth
// has at that scale counts as noise, as it should.
//
// Holes. A projector or a second imager that cannot see the surface behind a near edge leaves
// no reading there: the hole lies on the far side of the step. So a hole is filled with the
// farther of the valid depths that bound it, along its row or its column, whichever run is shorter
// (the nearer evidence). The near surface then ends in a step at its own last valid pixel, and
// the search finds the contact there, judged from valid depth on both sides. Holes that reach the
// image border stay holes.
#pragma once

#include "graspfind/types.hpp"

#include <opencv2/core.hpp>

#include <cstdint>
#include <vector>

namespace graspfind {

// The frame's depth noise: sigma_1m at one metre, and sigma_at(z) = sigma_1m * z^2.
struct NoiseEstimate {
    double sigma_1m = 0.0;     //!< metres of axial noise at 1 m of depth
    double reference_m = 0.0;  //!< median depth of the samples the estimate came from
    int samples = 0;           //!< patches it came from; 0: no estimate (sigma 0)
    double sigma_at(double z) const { return sigma_1m * z * z; }
    //! The noise at the reference depth, the frame's typical noise.
    double sigma_m() const { return sigma_at(reference_m); }
};

// From the patches, as above: one every 32 pixels each way and the mirror image of each (so a
// mirrored frame gives the same estimate), each read at every other pixel (9 x 9 readings), those
// with a missing reading skipped. Their RMS's lower quartile / 0.946 is sigma_1m; fewer than 50
// patches give no estimate.
NoiseEstimate estimate_noise(const DepthView& depth);

// A copy of `depth` as float32 metres (no reading: 0) with its interior holes filled as above,
// into `out` (rows * cols, C order). `scratch` keeps its planes across frames. Returns the pixels
// without a reading and how many of them were filled.
struct FilledHoles {
    int holes = 0;
    int filled = 0;
};
struct HoleScratch {
    std::vector<int> run;            // each filled hole's shortest run so far
    std::vector<std::uint8_t> hole;  // each pixel's mark: a reading, a hole, a filled hole
};
FilledHoles fill_holes(const DepthView& depth, std::vector<float>& out, HoleScratch& scratch);

// Averages each valid pixel of `depth` (float32, C order, rows x cols, no reading: 0) over the
// valid pixels of its (2 radius + 1)^2 window (the border replicated), except within `radius` of an edge pixel
// (`edges`, linear indices), where a window would mix two surfaces: there the depth stays as measured. Flat faces lose
// noise by the window's side; steps keep their place and height. `scratch` keeps the planes it needs across frames (a
// kept one allocates nothing after the first). The window means are of the readings in whole units of this (10 um: a
// mean within 5 um of the float one), summed in integers (smooth_away_from_edges says why).
constexpr double kWindowSumUnitM = 1e-5;
struct SmoothingScratch {
    cv::Mat1b near_edge;
    std::vector<std::int32_t> units;                     // the window's rows of readings, in kWindowSumUnitM
    std::vector<std::int32_t> column_sum, column_count;  // one row's window columns, padded
    std::vector<int> hole_rows_before;                   // how many of the rows before r have a hole
};
void smooth_away_from_edges(std::vector<float>& depth, int rows, int cols, const std::vector<int>& edges, int radius,
                            SmoothingScratch& scratch);

// The thresholds that depend on the noise, never below the configured ones (a clean frame keeps
// its config): an edge at least 3 sigma (the magnitude of a pure-noise gradient exceeds t with
// probability exp(-t^2 / sigma^2)); the surface tolerance and the foreground height at least
// 4 sigma (a walk tests up to a hundred depths against it).
Config adapted_to_noise(const Config& config, double sigma_m);

// Sensors blend the two sides of a depth step over a pixel or two (stereo matching windows, edge
// filters, flying pixels); a renderer does not, and its only noise is rounding. So a frame whose
// noise exceeds kRenderedNoiseM is a sensor's, and the search starts its walks past up to
// kSensorBlendPx blended pixels; a rendered frame's edges are read as they are.
constexpr double kRenderedNoiseM = 1e-5;
constexpr int kSensorBlendPx = 2;
inline bool from_a_sensor(const NoiseEstimate& noise) {
    return noise.sigma_m() > kRenderedNoiseM;
}
inline int blend_px_for(const NoiseEstimate& noise) {
    return from_a_sensor(noise) ? kSensorBlendPx : 0;
}

// Noise above this (metres, at the reference depth) is smoothed: below it the configured
// tolerances absorb it (4 sigma is under half of the default 4 mm flatness).
constexpr double kSmoothAboveSigmaM = 0.0005;
constexpr int kSmoothingRadiusPx = 3;  // 7 x 7: noise / 7 on a flat face

}  // namespace graspfind
