#include "graspfind/image_header.hpp"

#include "files.hpp"
#include "graspfind/io.hpp"

#include <algorithm>
#include <array>
#include <cstring>
#include <vector>

namespace graspfind {
namespace {

using io_detail::fail;
using io_detail::read_at;

constexpr std::size_t max_header_bytes = std::size_t{1} << 20;

std::uint64_t big_endian(const std::string& b, std::size_t at, int n) {
    std::uint64_t v = 0;
    for (int k = 0; k < n; ++k) v = (v << 8) | static_cast<unsigned char>(b[at + static_cast<std::size_t>(k)]);
    return v;
}

std::uint64_t little_endian(const std::string& b, std::size_t at, int n) {
    std::uint64_t v = 0;
    for (int k = n - 1; k >= 0; --k) v = (v << 8) | static_cast<unsigned char>(b[at + static_cast<std::size_t>(k)]);
    return v;
}

// Saturating arithmetic: a hostile header's product must not wrap round to a small size.
std::uint64_t times(std::uint64_t a, std::uint64_t b) {
    if (a != 0 && b > UINT64_MAX / a) return UINT64_MAX;
    return a * b;
}

ImageHeader sized(const char* format, std::uint64_t width, std::uint64_t height, std::uint64_t bytes_per_pixel,
                  const std::string& path) {
    if (width == 0 || height == 0) {
        fail(path, std::string("malformed ") + format + " header: declares " + std::to_string(width) + " x " +
                       std::to_string(height) + " pixels");
    }
    return {format, width, height, times(times(width, height), bytes_per_pixel)};
}

// PNG: the signature, then the IHDR chunk: width, height (big-endian), bit depth, colour type.
ImageHeader png_header(const std::string& path, const std::string& head) {
    if (head.size() < 26 || head.compare(12, 4, "IHDR") != 0) fail(path, "truncated or malformed PNG header (no IHDR)");
    const std::uint64_t bits = static_cast<unsigned char>(head[24]);
    const int colour = static_cast<unsigned char>(head[25]);
    // Decoded channels as OpenCV gives them: grey 1, RGB 3; palette, grey + alpha and RGBA up to 4.
    const std::uint64_t channels = colour == 0 ? 1 : colour == 2 ? 3 : 4;
    return sized("PNG", big_endian(head, 16, 4), big_endian(head, 20, 4), channels * (bits > 8 ? 2 : 1), path);
}

// JPEG: segments from SOI; the frame header (SOF0..SOF15 but DHT, JPG, DAC) holds precision,
// height, width and the number of components.
ImageHeader jpeg_header(const std::string& path) {
    std::uint64_t at = 2;
    for (int segment = 0; segment < 1024 && at < max_header_bytes; ++segment) {
        const std::string m = read_at(path, at, 10);
        if (m.size() < 4 || static_cast<unsigned char>(m[0]) != 0xFF) break;
        const int marker = static_cast<unsigned char>(m[1]);
        if (marker == 0xFF) {  // fill byte
            ++at;
            continue;
        }
        if (marker == 0xD8 || (marker >= 0xD0 && marker <= 0xD7) || marker == 0x01) {  // no length
            at += 2;
            continue;
        }
        if (marker == 0xD9 || marker == 0xDA) break;  // end of image, start of scan: no frame header before
        const std::uint64_t length = big_endian(m, 2, 2);
        const bool frame = marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
        if (frame) {
            if (m.size() < 10) break;
            const std::uint64_t precision = static_cast<unsigned char>(m[4]);
            const std::uint64_t components = static_cast<unsigned char>(m[9]);
            return sized("JPEG", big_endian(m, 7, 2), big_endian(m, 5, 2),
                         std::max<std::uint64_t>(components, 3) * (precision > 8 ? 2 : 1), path);
        }
        if (length < 2) break;
        at += 2 + length;
    }
    fail(path, "truncated or malformed JPEG (no frame header)");
}

// TIFF (classic and BigTIFF, either byte order): the first image file directory, as OpenCV's
// decoder reads the first page. A tiled file also allocates one tile, which is counted.
ImageHeader tiff_header(const std::string& path, const std::string& head) {
    const bool le = head[0] == 'I';
    const auto num = [le](const std::string& b, std::size_t at, int n) {
        return le ? little_endian(b, at, n) : big_endian(b, at, n);
    };
    const bool big = num(head, 2, 2) == 43;
    if (head.size() < (big ? 16u : 8u)) fail(path, "truncated TIFF header");
    const std::uint64_t ifd = big ? num(head, 8, 8) : num(head, 4, 4);
    const int count_size = big ? 8 : 2, entry_size = big ? 20 : 12, value_size = big ? 8 : 4;
    const std::string count_bytes = read_at(path, ifd, static_cast<std::size_t>(count_size));
    if (count_bytes.size() < static_cast<std::size_t>(count_size)) fail(path, "truncated TIFF (no image directory)");
    const std::uint64_t entries = num(count_bytes, 0, count_size);
    if (entries == 0 || entries > 4096)
        fail(path, "malformed TIFF image directory (" + std::to_string(entries) + " entries)");
    const std::string dir = read_at(path, ifd + static_cast<std::uint64_t>(count_size),
                                    static_cast<std::size_t>(entries) * static_cast<std::size_t>(entry_size));
    if (dir.size() < entries * static_cast<std::uint64_t>(entry_size)) fail(path, "truncated TIFF image directory");

    std::uint64_t width = 0, height = 0, bits = 1, samples = 1, tile_width = 0, tile_height = 0;
    // A size tag given twice is ambiguous: libtiff keeps the first and this reader would keep the
    // last, so the budget would guard a size other than the one decoded. Such a file is refused.
    const auto sizes_tag = [](std::uint64_t tag) {
        return tag == 256 || tag == 257 || tag == 258 || tag == 277 || tag == 322 || tag == 323;
    };
    std::vector<std::uint64_t> size_tags_seen;
    for (std::uint64_t e = 0; e < entries; ++e) {
        const std::size_t at = static_cast<std::size_t>(e) * static_cast<std::size_t>(entry_size);
        const std::uint64_t tag = num(dir, at, 2), type = num(dir, at + 2, 2);
        if (sizes_tag(tag)) {
            if (std::find(size_tags_seen.begin(), size_tags_seen.end(), tag) != size_tags_seen.end())
                fail(path, "malformed TIFF image directory (tag " + std::to_string(tag) + " appears twice)");
            size_tags_seen.push_back(tag);
        }
        const int size = type == 3 ? 2 : type == 4 ? 4 : type == 16 ? 8 : 0;  // SHORT, LONG, LONG8
        if (size == 0 || size > value_size) continue;
        // The first value, inline (BitsPerSample with several samples may point elsewhere: read there).
        const std::uint64_t count = num(dir, at + 4, big ? 8 : 4);
        std::size_t value_at = at + 4 + static_cast<std::size_t>(big ? 8 : 4);
        std::string out_of_line;
        if (count * static_cast<std::uint64_t>(size) > static_cast<std::uint64_t>(value_size)) {
            out_of_line = read_at(path, num(dir, value_at, value_size), static_cast<std::size_t>(size));
            if (out_of_line.size() < static_cast<std::size_t>(size)) fail(path, "truncated TIFF tag value");
        }
        const std::uint64_t value = out_of_line.empty() ? num(dir, value_at, size) : num(out_of_line, 0, size);
        if (tag == 256) width = value;
        if (tag == 257) height = value;
        if (tag == 258) bits = value;
        if (tag == 277) samples = value;
        if (tag == 322) tile_width = value;
        if (tag == 323) tile_height = value;
    }
    // OpenCV decodes what it does not read natively through RGBA, 4 bytes a pixel.
    const std::uint64_t pixel = std::max<std::uint64_t>(4, times(samples, (bits + 7) / 8));
    ImageHeader h = sized("TIFF", width, height, pixel, path);
    h.decoded_bytes = std::min(UINT64_MAX - 1, h.decoded_bytes) + times(times(tile_width, tile_height), pixel);
    return h;
}

// OpenEXR: the version field, then attributes (name, type, size, value) up to an empty name;
// dataWindow (box2i) gives the size, channels (chlist) the number of channels.
ImageHeader exr_header(const std::string& path) {
    const std::string b = read_at(path, 0, max_header_bytes);
    std::size_t at = 8;
    const auto text = [&](std::string& out) {
        const std::size_t end = b.find('\0', at);
        if (end == std::string::npos || end - at > 255) return false;
        out = b.substr(at, end - at);
        at = end + 1;
        return true;
    };
    std::uint64_t width = 0, height = 0, channels = 0;
    bool has_window = false;
    for (std::string name, type; text(name) && !name.empty();) {
        if (!text(type) || b.size() < at + 4) break;
        const std::uint64_t size = little_endian(b, at, 4);
        at += 4;
        if (size > b.size() - at) break;
        if (name == "dataWindow" && type == "box2i" && size == 16) {
            const auto coord = [&](std::size_t k) {
                return static_cast<std::int64_t>(static_cast<std::int32_t>(little_endian(b, at + 4 * k, 4)));
            };
            if (coord(2) < coord(0) || coord(3) < coord(1)) fail(path, "malformed EXR header (empty dataWindow)");
            width = static_cast<std::uint64_t>(coord(2) - coord(0)) + 1;
            height = static_cast<std::uint64_t>(coord(3) - coord(1)) + 1;
            has_window = true;
        }
        if (name == "channels" && type == "chlist") {
            // Each channel: its name, then 16 bytes (type, linear, reserved, x and y sampling).
            const std::size_t end = at + static_cast<std::size_t>(size);
            for (std::size_t c = at; c < end && b[c] != '\0'; ++channels) {
                const std::size_t name_end = b.find('\0', c);
                if (name_end == std::string::npos || name_end + 17 > end) break;
                c = name_end + 17;
            }
        }
        at += static_cast<std::size_t>(size);
    }
    if (!has_window) fail(path, "truncated or malformed EXR header (no dataWindow in its first 1 MiB)");
    // OpenCV decodes to float32, up to 4 channels, through a buffer as large again.
    return sized("EXR", width, height, 2 * 4 * std::clamp<std::uint64_t>(channels, 1, 4), path);
}

ImageHeader npy_header(const std::string& path) {
    const NpyHeader h = parse_npy_header(read_at(path, 0, max_header_bytes), path);
    if (h.shape.size() < 2) fail(path, "shape " + io_detail::shape_text(h.shape) + " is not an image");
    std::uint64_t item = 8;  // the largest dtype graspfind reads
    for (std::uint64_t d : std::vector<std::uint64_t>(h.shape.begin() + 2, h.shape.end())) item = times(item, d);
    return sized(".npy", h.shape[1], h.shape[0], item, path);
}

}  // namespace

ImageHeader read_image_header(const std::string& path) {
    io_detail::require_file(path);
    const std::string head = read_at(path, 0, 64);
    const auto starts = [&head](const char* magic, std::size_t n) { return head.compare(0, n, magic, n) == 0; };
    if (starts("\x89PNG\r\n\x1a\n", 8)) return png_header(path, head);
    if (starts("\xFF\xD8\xFF", 3)) return jpeg_header(path);
    if (starts("II*\0", 4) || starts("MM\0*", 4) || starts("II+\0", 4) || starts("MM\0+", 4))
        return tiff_header(path, head);
    if (starts("\x76\x2F\x31\x01", 4)) return exr_header(path);
    if (starts("\x93NUMPY", 6)) return npy_header(path);
    fail(path, "not an image graspfind reads (PNG, JPEG, TIFF, EXR or .npy, told by their first bytes)");
}

void check_image_budget(const ImageHeader& header, std::uint64_t file_bytes, long long max_pixels,
                        const std::string& path, std::uint64_t work_bytes_per_pixel) {
    const std::uint64_t pixels = times(header.width, header.height);
    if (max_pixels < 0 || pixels > static_cast<std::uint64_t>(max_pixels)) {
        fail(path, header.format + " declares " + std::to_string(header.width) + " x " + std::to_string(header.height) +
                       " = " + std::to_string(pixels) + " pixels, over the pixel budget of " +
                       std::to_string(max_pixels) + " (max_pixels, --max-pixels)");
    }
    const std::uint64_t work = times(pixels, work_bytes_per_pixel);
    const std::uint64_t needs = std::min(UINT64_MAX - work, header.decoded_bytes) + work;
    const std::uint64_t allowed = std::max(bomb_floor_bytes, times(bomb_ratio, file_bytes));
    if (needs > allowed) {
        fail(path, header.format + " declares " + std::to_string(header.width) + " x " + std::to_string(header.height) +
                       " pixels, " + std::to_string(needs >> 20) + " MiB to decode and search from a file of " +
                       std::to_string(file_bytes) + " bytes: refused as a decompression bomb (over " +
                       std::to_string(bomb_ratio) + " times the file above " + std::to_string(bomb_floor_bytes >> 20) +
                       " MiB; save such a frame uncompressed, as .npy)");
    }
}

}  // namespace graspfind
