// libFuzzer target: graspfind::read_image_header and check_image_budget (the PNG, JPEG, TIFF,
// EXR and .npy header parsers that guard every decode, issue 17), then read_depth and read_rgb
// under a small pixel budget, on arbitrary bytes written to a file (the readers take paths).
//
// The readers may throw std::invalid_argument whose message starts with the path; anything else
// escaping, a crash, a leak or an allocation beyond -rss_limit_mb is a bug. A header read must
// declare a non-empty image and at least a byte a decoded pixel; an image read must have the size
// its header declared (else the budget guards a size that is not the one decoded).
#include "graspfind/image_header.hpp"
#include "graspfind/io.hpp"

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <stdexcept>
#include <string>

namespace {

[[noreturn]] void bug(const std::string& what) {
    std::fprintf(stderr, "fuzz_image_header: %s\n", what.c_str());
    std::abort();
}

// Small enough that decoding stays fast: what passes is at most 64 x 64 pixels.
constexpr long long budget = 64 * 64;

const std::string& input_path() {
    static const std::string path = "/tmp/fuzz_image_header." + std::to_string(getpid());
    return path;
}

// Runs `read`; true when it returned, false on the documented rejection.
template <typename Read>
bool accepted(const Read& read, const std::string& path) {
    try {
        read();
        return true;
    } catch (const std::invalid_argument& e) {
        if (std::string(e.what()).rfind(path + ": ", 0) != 0) bug(std::string("message without the path: ") + e.what());
        return false;
    }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string& path = input_path();
    {
        std::ofstream out(path, std::ios::binary | std::ios::trunc);
        out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
        if (!out) bug("cannot write " + path);
    }
    graspfind::ImageHeader header;
    if (!accepted([&] { header = graspfind::read_image_header(path); }, path)) return 0;
    if (header.width == 0 || header.height == 0) bug("a header declaring no pixels was accepted");
    if (header.decoded_bytes / header.width < header.height) bug("decoded_bytes under a byte a pixel");
    // What each reader decodes: a file inside the budget and the bomb rule for its work a pixel,
    // at the size its header declares.
    const auto check_decoded = [&](const cv::Mat& image, const char* reader, std::uint64_t work_bytes_per_pixel) {
        if (!accepted([&] { graspfind::check_image_budget(header, size, budget, path, work_bytes_per_pixel); }, path))
            bug(std::string(reader) + " decoded a file check_image_budget refuses");
        if (static_cast<std::uint64_t>(image.cols) != header.width ||
            static_cast<std::uint64_t>(image.rows) != header.height) {
            bug(std::string(reader) + ": the " + header.format + " header declares " + std::to_string(header.width) +
                " x " + std::to_string(header.height) + ", decoded " + std::to_string(image.cols) + " x " +
                std::to_string(image.rows));
        }
    };
    graspfind::DepthImage depth;
    if (accepted([&] { depth = graspfind::read_depth(path, std::nullopt, budget); }, path)) {
        check_decoded(depth.data, "read_depth", graspfind::depth_work_bytes_per_pixel);
    }
    graspfind::RgbImage rgb;
    if (accepted([&] { rgb = graspfind::read_rgb(path, budget); }, path)) {
        if (rgb.data.type() != CV_8UC3) bug("read_rgb gave no 8-bit RGB image");
        check_decoded(rgb.data, "read_rgb", graspfind::rgb_work_bytes_per_pixel);
    }
    return 0;
}
