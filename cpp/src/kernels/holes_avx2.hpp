// fill_holes' copy as an AVX2 kernel (kernels/holes_avx2.cpp, compiled with -mavx2): eight
// columns at a time, the bits of conditioning.cpp's scalar loop. Call only where avx2_enabled().
#pragma once

#include <cstdint>

namespace graspfind::kernels {

//! A row's leading columns in whole eights: `row` copied to `out` (which may be `row`) with each
//! pixel that has no reading (has_reading) as 0, its byte in `hole` 1 there and 0 elsewhere, and
//! OR-ed into `column_has_hole`; `holes` counts them. Returns the columns done.
int copy_row_marking_holes_avx2(const float* row, float* out, std::uint8_t* hole, std::uint8_t* column_has_hole,
                                int cols, int& holes);

}  // namespace graspfind::kernels
