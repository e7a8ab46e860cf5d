// The size an image file declares, read from its header alone, so that a hostile file (a PNG of
// zeros that declares 20000 x 20000 pixels, a truncated TIFF that declares 32767 x 32767) is
// refused before anything is decoded or allocated.
//
// Why our own parsers: OpenCV 4.6 has no call that gives an image's size without decoding it for
// every format (cv::imcount counts pages; IMREAD_REDUCED_* still decodes, and allocates at the
// declared size). The headers read here are small and fixed: a PNG's IHDR, a JPEG's frame header,
// a TIFF's first directory, an EXR's header attributes, a .npy's dict. Every read is bounded
// (a few bytes at a time, at most 1 MiB in all), and no field of the file decides how much is read.
#pragma once

#include <cstdint>
#include <string>

namespace graspfind {

struct ImageHeader {
    std::string format;               //!< "PNG", "JPEG", "TIFF", "EXR" or ".npy"
    std::uint64_t width = 0;          //!< columns
    std::uint64_t height = 0;         //!< rows
    std::uint64_t decoded_bytes = 0;  //!< what decoding it allocates, an upper estimate from the header
};

// The declared size of a PNG, JPEG, TIFF (classic or BigTIFF), OpenEXR or .npy file, told by its
// magic bytes. Throws std::invalid_argument starting with the path: a file of another format, or
// a header that is truncated or malformed.
ImageHeader read_image_header(const std::string& path);

// What graspfind allocates for a file's pixels beyond decoding them. As depth: find_grasp's
// planes, at most 40 bytes a pixel (README, "Peak memory"; tests/python/test_memory.py), and the
// float32 copy of 16-bit depth. As colour: the RGB copy of OpenCV's BGR.
constexpr std::uint64_t depth_work_bytes_per_pixel = 44;
constexpr std::uint64_t rgb_work_bytes_per_pixel = 3;

// The decompression-bomb rule: a file may make graspfind allocate (decoding it, then the work
// above) at most max(bomb_floor_bytes, bomb_ratio x its own size), so a file under 1 MiB at most
// 112 MiB: with graspfind_cli's 52 MB at rest and its 16 MiB constant that is under 200 MB (a
// 16-bit PNG of 2.5 megapixels measures 31 bytes a pixel, not 46; a colour image's 6 are exact).
// Every depth frame up to 2.5 megapixels passes whatever its size; a larger 16-bit PNG must not
// compress more than 4.9-fold (sensor depth does not: noise), a larger float TIFF or EXR not more
// than about 9-fold. What is refused is a large image of almost nothing (save such a frame as
// .npy, whose size is its data's: it always passes).
constexpr std::uint64_t bomb_floor_bytes = std::uint64_t{112} << 20;
constexpr std::uint64_t bomb_ratio = 112;

// Throws std::invalid_argument starting with `path` when the header declares more than
// max_pixels pixels (the pixel budget, Config::max_pixels), or makes graspfind allocate more than
// the rule above allows for a file of `file_bytes`, `work_bytes_per_pixel` being the work beyond
// decoding (depth_work_bytes_per_pixel or rgb_work_bytes_per_pixel).
void check_image_budget(const ImageHeader& header, std::uint64_t file_bytes, long long max_pixels,
                        const std::string& path, std::uint64_t work_bytes_per_pixel);

}  // namespace graspfind
