// The gradient's AVX2 kernels (kernels/gradient_avx2.cpp, compiled with -mavx2): call only where
// avx2_enabled(). The row kernels read one interior row of a view whose rows are contiguous
// arrays, with the rows above and below it, over columns [c0, c1) with 1 <= c0 and c1 <= cols - 1,
// and return the first column they left to gradient.cpp's scalar reference.
#pragma once

#include <cstddef>
#include <cstdint>

namespace graspfind::kernels {

// gx, gy and, where `mag` is not null, the magnitude of columns [c0, the result): the reference's
// bits. The result is c0 where some magnitude lay too near a float rounding boundary to trust.
int gradient_row_avx2(const float* above, const float* row, const float* below, int c0, int c1, float* gx, float* gy,
                      float* mag);
int gradient_row_avx2(const double* above, const double* row, const double* below, int c0, int c1, float* gx, float* gy,
                      float* mag);

//! A column the edge test must look at; `sure` where it is an edge without the exact test.
struct EdgeCandidate {
    int column;
    bool sure;
};
struct EdgeCandidates {
    int next_column;  //!< the first column not looked at
    int count;        //!< how many candidates were written
};

// gradient.cpp's edge bounds a register of columns at a time: every column of [c0, next_column)
// whose q = (right - left)^2 + (up - down)^2, in T, is not below `maybe` (NaN included) goes to
// `out` (room for c1 - c0) in column order, sure where q >= `certain` and the stencil is valid.
EdgeCandidates edge_candidates_avx2(const float* above, const float* row, const float* below, int c0, int c1,
                                    float maybe, float certain, EdgeCandidate* out);
EdgeCandidates edge_candidates_avx2(const double* above, const double* row, const double* below, int c0, int c1,
                                    double maybe, double certain, EdgeCandidate* out);

//! Rows r - 3 half_span, r - half_span, r, r + half_span and r + 3 half_span of a float view.
struct BlendedRows {
    const float *far_above, *above, *row, *below, *far_below;
};

// add_blended_steps' scan a register of pixels at a time, gradient.cpp's blended_candidates_scalar
// arithmetic in float, on columns [c0, c1) with 3 half_span <= c0 and c1 <= cols - 3 half_span:
// the columns that may pass, into `out` (room for c1 - c0) in column order.
EdgeCandidates blended_candidates_avx2(const BlendedRows& rows, int half_span, int c0, int c1, float least,
                                       float noise_scale, int* out);

//! GradientTiles::ExponentRange's fields, without its member functions.
struct ExponentBits {
    std::uint32_t largest, smallest;
    bool unusual;
};

// The exponent range of sixteen columns (a tile's width) of gx and gy from their first values on,
// over `rows` rows `row_bytes` apart in both planes.
ExponentBits exponent_range_16_avx2(const float* gx, const float* gy, std::ptrdiff_t row_bytes, int rows);

}  // namespace graspfind::kernels
