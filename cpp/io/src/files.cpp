#include "files.hpp"

#include <filesystem>
#include <fstream>

namespace graspfind::io_detail {

void require_file(const std::string& path) {
    std::error_code ec;
    const auto status = std::filesystem::status(path, ec);
    if (ec || !std::filesystem::exists(status)) fail(path, "no such file");
    if (!std::filesystem::is_regular_file(status)) fail(path, "is not a regular file");
    std::ifstream in(path, std::ios::binary);
    if (!in) fail(path, "cannot be opened for reading");
}

std::string read_bytes(const std::string& path) {
    // Sized from the file, in one allocation: `out << in.rdbuf()` swallowed std::bad_alloc as a
    // short read, so a large frame under memory pressure came out as a truncated file (exit 2).
    const std::uint64_t size = file_size(path);
    std::ifstream in(path, std::ios::binary);
    if (!in) fail(path, "cannot be opened for reading");
    std::string out(static_cast<std::size_t>(size), '\0');
    in.read(out.data(), static_cast<std::streamsize>(size));
    if (in.bad() || in.gcount() != static_cast<std::streamsize>(size)) fail(path, "cannot be read");
    return out;
}

std::string read_at(const std::string& path, std::uint64_t offset, std::size_t count) {
    std::ifstream in(path, std::ios::binary);
    if (!in) fail(path, "cannot be opened for reading");
    in.seekg(static_cast<std::streamoff>(offset));
    if (!in) return {};
    std::string out(count, '\0');
    in.read(out.data(), static_cast<std::streamsize>(count));
    if (in.bad()) fail(path, "cannot be read");
    out.resize(static_cast<std::size_t>(in.gcount()));
    return out;
}

std::uint64_t file_size(const std::string& path) {
    require_file(path);
    std::error_code ec;
    const auto size = std::filesystem::file_size(path, ec);
    if (ec) fail(path, "cannot be read");
    return static_cast<std::uint64_t>(size);
}

}  // namespace graspfind::io_detail
