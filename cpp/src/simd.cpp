#include "graspfind/simd.hpp"

#include "cpu.hpp"

#include <atomic>

namespace graspfind {
namespace {

std::atomic<bool> enabled{true};

bool processor_has_avx2() {
#ifdef GRASPFIND_AVX2
    static const bool yes = __builtin_cpu_supports("avx2");
    return yes;
#else
    return false;
#endif
}

}  // namespace

void set_avx2_enabled(bool on) {
    enabled.store(on, std::memory_order_relaxed);
}

bool avx2_enabled() {
    return processor_has_avx2() && enabled.load(std::memory_order_relaxed);
}

}  // namespace graspfind
