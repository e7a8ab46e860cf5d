// Order statistics the stages share (internal).
#pragma once

#include <algorithm>
#include <cstddef>
#include <vector>

namespace graspfind {

//! The median of a non-empty vector (the upper one of an even count); reorders the values.
inline double median_of(std::vector<double>& values) {
    const auto middle = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
    std::nth_element(values.begin(), middle, values.end());
    return *middle;
}

//! A normal distribution's sigma from absolute deviations (1.4826 times their median): robust
//! to the outliers among them. Reorders the values.
inline double robust_sigma(std::vector<double>& absolute_deviations) {
    return 1.4826 * median_of(absolute_deviations);
}

}  // namespace graspfind
