// Whether graspfind's AVX2 kernels may run. They run where the processor has AVX2 unless turned
// off here; each has a scalar path that gives the same bits, and the tests turn AVX2 off to
// check exactly that.
#pragma once

namespace graspfind {

void set_avx2_enabled(bool enabled);
//! Whether the AVX2 kernels run: the processor has AVX2 and they are not turned off.
bool avx2_enabled();

}  // namespace graspfind
