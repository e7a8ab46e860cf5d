// fill_holes' copy's AVX2 kernel (conditioning.cpp keeps the scalar reference and the dispatch):
// compiled with -mavx2, and run only where avx2_enabled(). It reads and writes raw arrays only,
// so this file instantiates no inline function it shares with the scalar files.
#include "holes_avx2.hpp"

#include "../cpu.hpp"

#include <array>
#include <cstring>

#ifdef GRASPFIND_AVX2
namespace graspfind::kernels {

namespace {

// The eight hole bytes of each 8-bit mask of readings: byte j is 1 where bit j is 0.
constexpr std::array<std::uint64_t, 256> hole_bytes() {
    std::array<std::uint64_t, 256> bytes{};
    for (unsigned m = 0; m < 256; ++m) {
        for (unsigned j = 0; j < 8; ++j) {
            if (!(m >> j & 1u)) bytes[m] |= std::uint64_t{1} << (8 * j);
        }
    }
    return bytes;
}
constexpr std::array<std::uint64_t, 256> kHoleBytes = hole_bytes();

}  // namespace

int copy_row_marking_holes_avx2(const float* row, float* out, std::uint8_t* hole, std::uint8_t* column_has_hole,
                                int cols, int& holes) {
    int c = 0;
    for (; c + 8 <= cols; c += 8) {
        const __m256 z = _mm256_loadu_ps(row + c);
        const __m256 reading = valid_depth8(z);
        _mm256_storeu_ps(out + c, _mm256_and_ps(z, reading));
        const auto readings = static_cast<unsigned>(_mm256_movemask_ps(reading));
        holes += 8 - __builtin_popcount(readings);
        const std::uint64_t bytes = kHoleBytes[readings];
        std::memcpy(hole + c, &bytes, sizeof bytes);
        std::uint64_t seen;
        std::memcpy(&seen, column_has_hole + c, sizeof seen);
        seen |= bytes;
        std::memcpy(column_has_hole + c, &seen, sizeof seen);
    }
    return c;
}

}  // namespace graspfind::kernels
#endif
