// What counts as a depth reading, for every stage that reads the depth image.
#pragma once

namespace graspfind {

//! Whether a depth reading is usable: finite and positive (0, NaN, inf and negatives are no reading).
inline bool valid_depth(double z) {
    return z > 0.0 && z < 1e30;
}

//! valid_depth of a float reading as 0 or 1, without a branch, for whole-row loops the compiler
//! vectorises. The same test: no float lies between 1e30 and 1e30f.
inline int has_reading(float z) {
    return static_cast<int>(z > 0.0f) & static_cast<int>(z < 1e30f);
}

}  // namespace graspfind
