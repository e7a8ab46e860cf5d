// The smoothing's AVX2 kernel (kernels/smoothing_avx2.cpp, compiled with -mavx2): eight columns
// at a time, the bits of conditioning.cpp's scalar loops. Call only where avx2_enabled(). Each
// does the row's leading columns in whole eights and returns how many; the scalar loop does the
// rest.
#pragma once

#include <cstdint>

namespace graspfind::kernels {

//! A row's readings in whole units for the window sums: max(0, min(z per_metre + 0.5, most)),
//! truncated, where min and max are std::min and std::max (NaN: 0); `holes` counts those under 1.
int units_row_avx2(const float* row, std::int32_t* units, int cols, float per_metre, float most, int& holes);

//! The window's column sums and counts moved down a row: the row entering added, the one leaving taken.
int move_column_sums_avx2(std::int32_t* sum, std::int32_t* count, const std::int32_t* entering,
                          const std::int32_t* leaving, int cols);

//! blend_row: `sum` and `count` the padded column sums (count null where every window is full).
int blend_row_avx2(float* row, const std::int32_t* sum, const std::int32_t* count, const std::uint8_t* keep, int cols,
                   int side, float unit);

}  // namespace graspfind::kernels
