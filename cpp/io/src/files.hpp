// What every reader in graspfind_io shares: its error form ("PATH: what is wrong") and bounded
// file reads. Internal to cpp/io.
#pragma once

#include <opencv2/core.hpp>

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>

namespace graspfind::io_detail {

[[noreturn]] inline void fail(const std::string& name, const std::string& what) {
    throw std::invalid_argument(name + ": " + what);
}

// Throws "PATH: no such file" / "PATH: is not a regular file" / "PATH: cannot be opened for reading".
void require_file(const std::string& path);

// The whole file, read in one allocation (out of memory is std::bad_alloc); the errors of
// require_file, or "PATH: cannot be read".
std::string read_bytes(const std::string& path);

// At most `count` bytes from `offset` (fewer at the end of the file), never more: header parsers
// read this way so that no field of a hostile file decides how much is read or allocated.
std::string read_at(const std::string& path, std::uint64_t offset, std::size_t count);

// The file's size in bytes; the errors of require_file.
std::uint64_t file_size(const std::string& path);

// "(3, 4)", "(12,)": a shape as Python writes it.
template <typename Dims>
std::string shape_text(const Dims& shape) {
    std::string t = "(";
    for (std::size_t k = 0; k < shape.size(); ++k) {
        if (k) t += ", ";
        t += std::to_string(shape[k]);
    }
    if (shape.size() == 1) t += ",";
    return t + ")";
}

// The depth_scale of 16-bit depth files when none is given: millimetres.
constexpr double default_depth_scale = 0.001;

// 16-bit integer depth (CV_16UC1) to float32 metres by graspfind::depth_to_metres, `depth_scale`
// metres a unit (default_depth_scale if none). With `transposed`, `units` holds the image's
// columns as its rows (a Fortran-order array), and the result is the image the right way round.
cv::Mat integer_depth_to_metres(const cv::Mat& units, std::optional<double> depth_scale, bool transposed = false);

// Throws "NAME: depth_scale applies only to 16-bit integer depth; this is float metres" when a
// depth_scale is given for float depth: a second scaling would be silently wrong.
void require_no_depth_scale(const std::optional<double>& depth_scale, const std::string& name);

}  // namespace graspfind::io_detail
