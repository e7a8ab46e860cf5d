// Whether graspfind's AVX2 kernels may run. They run where the processor has AVX2 unless turned
// off here; each has a scalar path that gives the same bits, and the tests turn AVX2 off to
// check exactly that.
#pragma once

#include <atomic>

namespace graspfind {

void set_avx2_enabled(bool enabled);

namespace detail {
// Inline: the search asks about ten thousand times a frame. False until set at start-up (where
// a kernel asks before then, its scalar path runs: the same bits).
extern std::atomic<bool> avx2_on;
}  // namespace detail

//! Whether the AVX2 kernels run: the processor has AVX2 and they are not turned off.
inline bool avx2_enabled() {
    return detail::avx2_on.load(std::memory_order_relaxed);
}

}  // namespace graspfind
