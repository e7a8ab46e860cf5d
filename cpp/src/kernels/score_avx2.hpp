// The similarity scoring's AVX2 kernel (kernels/score_avx2.cpp, compiled with -mavx2): call only
// where avx2_enabled().
#pragma once

#include <cstddef>

namespace graspfind::kernels {

// score.cpp's packed candidates, one array a field, each with three entries of padding past the
// last candidate (so four lanes read from it stay inside).
struct PackedArrays {
    const double *x, *y, *width, *angle, *jaw_x, *jaw_y;
    double *support, *lo, *hi;
};

//! score.hpp's Similarity tolerances (this header includes no Eigen: see score_avx2.cpp).
struct SimilarityBounds {
    double radius_px, width_tolerance_px, angle_tolerance;
};

// score.cpp's add_similar_pairs_scalar four m at a time, from m_begin on: the same bits. Stops at
// the first four whose angles are pi or more apart (only angles given from outside), which need
// the scalar fmod, and returns where it stopped (m_end where it did all).
std::size_t add_similar_pairs_avx2(const PackedArrays& p, std::size_t k, std::size_t m_begin, std::size_t m_end,
                                   const SimilarityBounds& s);

}  // namespace graspfind::kernels
