#include "graspfind/simd.hpp"

#include "cpu.hpp"

namespace graspfind {
namespace {

bool processor_has_avx2() {
#ifdef GRASPFIND_AVX2
    __builtin_cpu_init();  // a static initializer may run before libgcc's own
    return __builtin_cpu_supports("avx2");
#else
    return false;
#endif
}

}  // namespace

std::atomic<bool> detail::avx2_on{processor_has_avx2()};

void set_avx2_enabled(bool on) {
    detail::avx2_on.store(on && processor_has_avx2(), std::memory_order_relaxed);
}

}  // namespace graspfind
