// File input and output (cpp/io, graspfind_io): every file is written here, in the test.
#include "graspfind/io.hpp"
#include "graspfind/pipeline.hpp"

#include "error_of.hpp"

#include "graspfind/image_header.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace graspfind {
namespace {

namespace fs = std::filesystem;

// A fresh directory per test, removed afterwards.
class TempDir {
public:
    TempDir() {
        std::random_device rd;
        dir_ = fs::temp_directory_path() / ("graspfind_test_io_" + std::to_string(rd()) + std::to_string(rd()));
        fs::create_directories(dir_);
    }
    ~TempDir() {
        std::error_code ec;
        fs::remove_all(dir_, ec);
    }
    std::string path(const std::string& name) const { return (dir_ / name).string(); }
    std::string write(const std::string& name, const std::string& bytes) const {
        std::ofstream out(path(name), std::ios::binary);
        out << bytes;
        return path(name);
    }

private:
    fs::path dir_;
};

bool starts_with(const std::string& s, const std::string& prefix) {
    return s.rfind(prefix, 0) == 0;
}

// A .npy file's bytes as NumPy writes them: magic, version, header length, the dict literal
// padded with spaces to a multiple of 64 bytes and ended by '\n', then the data.
std::string npy_from_dict(const std::string& dict, const std::string& data, int major = 1) {
    const std::size_t prefix = major == 1 ? 10 : 12;
    std::string header = dict;
    while ((prefix + header.size() + 1) % 64 != 0) header += ' ';
    header += '\n';
    std::string out = std::string("\x93NUMPY", 6) + static_cast<char>(major) + '\0';
    const std::size_t n = header.size();
    out += static_cast<char>(n & 0xff);
    out += static_cast<char>((n >> 8) & 0xff);
    if (major > 1) {
        out += static_cast<char>((n >> 16) & 0xff);
        out += static_cast<char>((n >> 24) & 0xff);
    }
    return out + header + data;
}

std::string npy_bytes(const std::string& descr, bool fortran, const std::string& shape, const std::string& data,
                      int major = 1) {
    return npy_from_dict(
        "{'descr': '" + descr + "', 'fortran_order': " + (fortran ? "True" : "False") + ", 'shape': " + shape + ", }",
        data, major);
}

template <typename T>
std::string raw(const std::vector<T>& values) {
    std::string s(values.size() * sizeof(T), '\0');
    std::memcpy(s.data(), values.data(), s.size());
    return s;
}

// A 3 x 4 image whose value at (r, c) is value(r, c); `fortran` gives the column-major bytes.
template <typename T>
std::vector<T> grid(bool fortran, const std::function<T(int, int)>& value) {
    std::vector<T> v;
    if (fortran) {
        for (int c = 0; c < 4; ++c)
            for (int r = 0; r < 3; ++r) v.push_back(value(r, c));
    } else {
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 4; ++c) v.push_back(value(r, c));
    }
    return v;
}

double metres(int r, int c) {
    return 0.5 + 0.01 * r + 0.001 * c + 1e-9;
}

void expect_metres(const DepthImage& d, int type) {
    ASSERT_EQ(d.rows(), 3);
    ASSERT_EQ(d.cols(), 4);
    ASSERT_EQ(d.data.type(), type);
    const DepthView v = d.view();
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 4; ++c) {
            const double expected =
                type == CV_32F ? static_cast<double>(static_cast<float>(metres(r, c))) : metres(r, c);
            EXPECT_EQ(v.at(r, c), expected) << r << ", " << c;
        }
    }
}

// What graspfind::depth_to_metres gives for one value: value * scale in double, rounded to float.
double in_metres(std::uint16_t value, double depth_scale) {
    return static_cast<double>(static_cast<float>(value * depth_scale));
}

// ---- depth images ----------------------------------------------------------------------------

TEST(DepthIo, SixteenBitPngIsMillimetres) {
    TempDir dir;
    cv::Mat mm(2, 3, CV_16UC1);
    const std::uint16_t values[] = {0, 600, 1234, 1, 999, 65535};
    std::memcpy(mm.data, values, sizeof values);
    ASSERT_TRUE(cv::imwrite(dir.path("depth.png"), mm));
    const DepthImage d = read_depth(dir.path("depth.png"));
    ASSERT_EQ(d.rows(), 2);
    ASSERT_EQ(d.cols(), 3);
    const DepthView v = d.view();
    ASSERT_EQ(d.data.type(), CV_32FC1);
    for (int k = 0; k < 6; ++k) EXPECT_EQ(v.at(k / 3, k % 3), in_metres(values[k], 0.001)) << k;
    EXPECT_EQ(v.at(0, 0), 0.0);  // no reading stays no reading
}

TEST(DepthIo, SixteenBitPngTakesTheGivenDepthScale) {
    TempDir dir;
    cv::Mat units(1, 3, CV_16UC1);
    const std::uint16_t values[] = {0, 6000, 12345};  // 0.1 mm, as the D405 and the ARC frames store it
    std::memcpy(units.data, values, sizeof values);
    ASSERT_TRUE(cv::imwrite(dir.path("depth.png"), units));
    const DepthImage depth = read_depth(dir.path("depth.png"), 0.0001);  // the view reads its pixels
    const DepthView v = depth.view();
    for (int k = 0; k < 3; ++k) EXPECT_EQ(v.at(0, k), in_metres(values[k], 0.0001)) << k;
    EXPECT_FLOAT_EQ(static_cast<float>(v.at(0, 1)), 0.6f);
}

TEST(DepthIo, BadDepthScaleIsNamed) {
    TempDir dir;
    ASSERT_TRUE(cv::imwrite(dir.path("depth.png"), cv::Mat(2, 2, CV_16UC1, cv::Scalar(600))));
    for (const double scale : {0.0, -0.001, std::nan("")}) {
        EXPECT_TRUE(starts_with(error_of([&] { read_depth(dir.path("depth.png"), scale); }),
                                "depth_scale: must be positive and finite"))
            << scale;
    }
}

TEST(DepthIo, DepthScaleForFloatDepthIsAnError) {
    TempDir dir;
    ASSERT_TRUE(cv::imwrite(dir.path("depth.tiff"), cv::Mat(2, 2, CV_32FC1, cv::Scalar(0.6))));
    EXPECT_EQ(
        error_of([&] { read_depth(dir.path("depth.tiff"), 0.001); }),
        dir.path("depth.tiff") + ": depth_scale applies only to 16-bit integer depth; this is float depth in metres");
    EXPECT_EQ(error_of([&] { parse_npy(npy_bytes("<f4", false, "(1, 1)", std::string(4, '\0')), "d.npy", 0.001); }),
              "d.npy: depth_scale applies only to 16-bit integer depth; this is float depth in metres");
}

TEST(DepthIo, EightBitPngIsRejectedNamingTheProblem) {
    TempDir dir;
    ASSERT_TRUE(cv::imwrite(dir.path("depth8.png"), cv::Mat(4, 4, CV_8UC1, cv::Scalar(100))));
    const std::string e = error_of([&] { read_depth(dir.path("depth8.png")); });
    EXPECT_TRUE(starts_with(e, dir.path("depth8.png") + ": ")) << e;
    EXPECT_NE(e.find("8-bit"), std::string::npos) << e;
    EXPECT_NE(e.find("16-bit PNG in millimetres"), std::string::npos) << e;
}

TEST(DepthIo, ColourPngIsRejectedAsDepth) {
    TempDir dir;
    ASSERT_TRUE(cv::imwrite(dir.path("colour.png"), cv::Mat(4, 4, CV_16UC3, cv::Scalar(1, 2, 3))));
    const std::string e = error_of([&] { read_depth(dir.path("colour.png")); });
    EXPECT_TRUE(starts_with(e, dir.path("colour.png") + ": ")) << e;
    EXPECT_NE(e.find("3 channels"), std::string::npos) << e;
}

TEST(DepthIo, FloatTiffIsMetres) {
    TempDir dir;
    cv::Mat m(3, 4, CV_32FC1);
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 4; ++c) m.at<float>(r, c) = static_cast<float>(metres(r, c));
    m.at<float>(0, 0) = 0.0f;
    ASSERT_TRUE(cv::imwrite(dir.path("depth.tiff"), m));
    const DepthImage d = read_depth(dir.path("depth.tiff"));
    ASSERT_EQ(d.data.type(), CV_32FC1);
    const DepthView v = d.view();
    EXPECT_EQ(v.at(0, 0), 0.0);
    EXPECT_EQ(v.at(2, 3), static_cast<double>(static_cast<float>(metres(2, 3))));
}

TEST(DepthIo, FloatExrIsMetres) {
    setenv("OPENCV_IO_ENABLE_OPENEXR", "1", 0);
    TempDir dir;
    cv::Mat m(3, 4, CV_32FC1, cv::Scalar(0.625));
    bool written = false;
    try {
        written = cv::imwrite(dir.path("depth.exr"), m);
    } catch (const cv::Exception&) {
    }
    if (!written) GTEST_SKIP() << "this OpenCV cannot write EXR";
    const DepthImage d = read_depth(dir.path("depth.exr"));
    ASSERT_EQ(d.data.type(), CV_32FC1);
    EXPECT_EQ(d.view().at(1, 2), 0.625);
}

TEST(DepthIo, MissingFileIsNamed) {
    TempDir dir;
    EXPECT_EQ(error_of([&] { read_depth(dir.path("none.png")); }), dir.path("none.png") + ": no such file");
    EXPECT_EQ(error_of([&] { read_rgb(dir.path("none.png")); }), dir.path("none.png") + ": no such file");
}

TEST(DepthIo, DirectoryIsNotAFile) {
    TempDir dir;
    EXPECT_EQ(error_of([&] { read_depth(dir.path("")); }), dir.path("") + ": is not a regular file");
}

TEST(DepthIo, GarbageIsNotAnImage) {
    TempDir dir;
    const std::string path = dir.write("depth.png", "this is not a PNG at all");
    const std::string e = error_of([&] { read_depth(path); });
    EXPECT_EQ(e, path + ": not an image graspfind reads (PNG, JPEG, TIFF, EXR or .npy, told by their first bytes)");
}

TEST(DepthIo, NpyIsRecognisedByItsMagicWhateverItsName) {
    TempDir dir;
    const std::string path =
        dir.write("depth.bin", npy_bytes("<f8", false, "(3, 4)", raw(grid<double>(false, metres))));
    expect_metres(read_depth(path), CV_64F);
}

// ---- RGB images ------------------------------------------------------------------------------

TEST(RgbIo, PngIsConvertedFromBgrToRgb) {
    TempDir dir;
    ASSERT_TRUE(cv::imwrite(dir.path("rgb.png"), cv::Mat(2, 3, CV_8UC3, cv::Scalar(10, 20, 30))));  // B, G, R
    const RgbImage rgb = read_rgb(dir.path("rgb.png"));
    const RgbView v = rgb.view();
    ASSERT_EQ(v.rows, 2);
    ASSERT_EQ(v.cols, 3);
    EXPECT_EQ(v.at(1, 2, 0), 30);
    EXPECT_EQ(v.at(1, 2, 1), 20);
    EXPECT_EQ(v.at(1, 2, 2), 10);
}

TEST(RgbIo, GreyAndFourChannelPngAreConverted) {
    TempDir dir;
    ASSERT_TRUE(cv::imwrite(dir.path("grey.png"), cv::Mat(2, 2, CV_8UC1, cv::Scalar(77))));
    ASSERT_TRUE(cv::imwrite(dir.path("bgra.png"), cv::Mat(2, 2, CV_8UC4, cv::Scalar(1, 2, 3, 255))));
    const RgbImage grey = read_rgb(dir.path("grey.png"));
    EXPECT_EQ(grey.data.type(), CV_8UC3);
    EXPECT_EQ(grey.view().at(1, 1, 2), 77);
    const RgbImage bgra = read_rgb(dir.path("bgra.png"));
    EXPECT_EQ(bgra.data.type(), CV_8UC3);
    EXPECT_EQ(bgra.view().at(0, 0, 0), 3);
}

TEST(RgbIo, SixteenBitRgbIsRejected) {
    TempDir dir;
    ASSERT_TRUE(cv::imwrite(dir.path("rgb16.png"), cv::Mat(2, 2, CV_16UC3, cv::Scalar(1000, 2000, 3000))));
    const std::string e = error_of([&] { read_rgb(dir.path("rgb16.png")); });
    EXPECT_EQ(e, dir.path("rgb16.png") + ": 16-bit image, rgb must be 8 bits a channel");
}

// ---- .npy ------------------------------------------------------------------------------------

TEST(ReadNpy, Float32InCOrder) {
    TempDir dir;
    const auto data = raw(grid<float>(false, [](int r, int c) { return static_cast<float>(metres(r, c)); }));
    expect_metres(read_depth(dir.write("d.npy", npy_bytes("<f4", false, "(3, 4)", data))), CV_32F);
}

TEST(ReadNpy, Float32InFortranOrder) {
    TempDir dir;
    const auto data = raw(grid<float>(true, [](int r, int c) { return static_cast<float>(metres(r, c)); }));
    expect_metres(read_depth(dir.write("d.npy", npy_bytes("<f4", true, "(3, 4)", data))), CV_32F);
}

TEST(ReadNpy, Float64InCOrder) {
    TempDir dir;
    expect_metres(read_depth(dir.write("d.npy", npy_bytes("<f8", false, "(3, 4)", raw(grid<double>(false, metres))))),
                  CV_64F);
}

TEST(ReadNpy, Float64InFortranOrder) {
    TempDir dir;
    expect_metres(read_depth(dir.write("d.npy", npy_bytes("<f8", true, "(3, 4)", raw(grid<double>(true, metres))))),
                  CV_64F);
}

std::uint16_t millimetres(int r, int c) {
    return static_cast<std::uint16_t>(r == 0 && c == 0 ? 0 : 500 + 10 * r + c);
}

void expect_millimetres(const DepthImage& d, double depth_scale = 0.001) {
    ASSERT_EQ(d.rows(), 3);
    ASSERT_EQ(d.cols(), 4);
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 4; ++c) EXPECT_EQ(d.view().at(r, c), in_metres(millimetres(r, c), depth_scale));
}

TEST(ReadNpy, Uint16IsMillimetresInCOrder) {
    TempDir dir;
    expect_millimetres(read_depth(
        dir.write("d.npy", npy_bytes("<u2", false, "(3, 4)", raw(grid<std::uint16_t>(false, millimetres))))));
}

TEST(ReadNpy, Uint16IsMillimetresInFortranOrder) {
    TempDir dir;
    expect_millimetres(
        read_depth(dir.write("d.npy", npy_bytes("<u2", true, "(3, 4)", raw(grid<std::uint16_t>(true, millimetres))))));
}

TEST(ReadNpy, Uint16TakesTheGivenDepthScaleInEitherOrder) {
    for (const bool fortran : {false, true}) {
        const auto bytes = npy_bytes("<u2", fortran, "(3, 4)", raw(grid<std::uint16_t>(fortran, millimetres)));
        expect_millimetres(parse_npy(bytes, "d.npy", 0.0001), 0.0001);
    }
}

TEST(ReadNpy, ReadsFormatVersionsTwoAndThree) {
    const auto data = raw(grid<double>(false, metres));
    expect_metres(parse_npy(npy_bytes("<f8", false, "(3, 4)", data, 2), "v2.npy"), CV_64F);
    expect_metres(parse_npy(npy_bytes("<f8", false, "(3, 4)", data, 3), "v3.npy"), CV_64F);
}

TEST(ReadNpy, AcceptsDoubleQuotesAndKeysInAnyOrder) {
    const std::string dict = "{\"shape\": (3,4), \"fortran_order\": False, \"descr\": \"<f8\"}";
    expect_metres(parse_npy(npy_from_dict(dict, raw(grid<double>(false, metres))), "d.npy"), CV_64F);
}

// Each malformed file gives one message that starts with its name and says what is wrong.
std::string npy_error(const std::string& bytes) {
    return error_of([&] { parse_npy(bytes, "depth.npy"); });
}

TEST(ReadNpy, RejectsBadMagic) {
    EXPECT_EQ(npy_error("\x93NUMPZ\x01\x00\x10\x00"), "depth.npy: not a .npy file (bad magic)");
    EXPECT_EQ(npy_error(""), "depth.npy: not a .npy file (bad magic)");
}

TEST(ReadNpy, RejectsUnknownVersion) {
    std::string bytes = npy_bytes("<f4", false, "(1, 1)", std::string(4, '\0'));
    bytes[6] = 4;
    EXPECT_EQ(npy_error(bytes), "depth.npy: unsupported .npy version 4.0 (1.0, 2.0 and 3.0 are read)");
}

TEST(ReadNpy, RejectsTruncatedFiles) {
    const std::string bytes = npy_bytes("<f4", false, "(3, 4)", std::string(48, '\0'));
    EXPECT_EQ(npy_error(bytes.substr(0, 8)), "depth.npy: truncated .npy file (no header length)");
    EXPECT_EQ(npy_error(bytes.substr(0, 40)), "depth.npy: truncated .npy header");
    EXPECT_EQ(npy_error(bytes.substr(0, bytes.size() - 1)),
              "depth.npy: data is 47 bytes but shape (3, 4) of '<f4' needs 48");
}

TEST(ReadNpy, RejectsDataOfTheWrongSize) {
    EXPECT_EQ(npy_error(npy_bytes("<f8", false, "(3, 4)", std::string(100, '\0'))),
              "depth.npy: data is 100 bytes but shape (3, 4) of '<f8' needs 96");
}

TEST(ReadNpy, RejectsInt64NamingTheDtype) {
    EXPECT_EQ(npy_error(npy_bytes("<i8", false, "(3, 4)", std::string(96, '\0'))),
              "depth.npy: unsupported dtype '<i8' (use float32, float64 or uint16)");
}

TEST(ReadNpy, RejectsBigEndianFloat) {
    EXPECT_EQ(npy_error(npy_bytes(">f4", false, "(3, 4)", std::string(48, '\0'))),
              "depth.npy: unsupported dtype '>f4' (use float32, float64 or uint16, little-endian)");
}

TEST(ReadNpy, RejectsUint8) {
    EXPECT_EQ(npy_error(npy_bytes("|u1", false, "(3, 4)", std::string(12, '\0'))),
              "depth.npy: unsupported dtype '|u1' (use float32, float64 or uint16)");
}

TEST(ReadNpy, RejectsThreeDimensionalShape) {
    EXPECT_EQ(npy_error(npy_bytes("<f4", false, "(3, 4, 3)", std::string(144, '\0'))),
              "depth.npy: shape (3, 4, 3) is not 2-D (depth must be rows x columns)");
}

TEST(ReadNpy, RejectsOneDimensionalShape) {
    EXPECT_EQ(npy_error(npy_bytes("<f4", false, "(12,)", std::string(48, '\0'))),
              "depth.npy: shape (12,) is not 2-D (depth must be rows x columns)");
}

TEST(ReadNpy, RejectsEmptyArray) {
    EXPECT_EQ(npy_error(npy_bytes("<f4", false, "(0, 4)", "")), "depth.npy: empty array, shape (0, 4)");
}

TEST(ReadNpy, RejectsAbsurdSizesBeforeAllocating) {
    EXPECT_EQ(npy_error(npy_bytes("<f8", false, "(4000000000, 4000000000)", std::string(8, '\0'))),
              "depth.npy: absurd shape (4000000000, 4000000000)");
    EXPECT_EQ(npy_error(npy_bytes("<f8", false, "(99999999999999999999999, 1)", "")),
              "depth.npy: absurd .npy shape: a dimension exceeds 2^40");
    // Fits an int on each side, but far more data than the file holds.
    EXPECT_EQ(npy_error(npy_bytes("<f8", false, "(100000000, 100)", std::string(8, '\0'))),
              "depth.npy: data is 8 bytes but shape (100000000, 100) of '<f8' needs 80000000000");
}

TEST(ReadNpy, RejectsMalformedHeaders) {
    const std::string data(48, '\0');
    auto with_dict = [&](const std::string& dict) { return npy_error(npy_from_dict(dict, data)); };
    EXPECT_EQ(with_dict("{'descr': '<f4', 'shape': (3, 4), }"), "depth.npy: malformed .npy header: no 'fortran_order'");
    EXPECT_EQ(with_dict("{'descr': '<f4', 'fortran_order': False, 'shape': (3, 4), 'x': 1}"),
              "depth.npy: malformed .npy header: unexpected key 'x'");
    EXPECT_EQ(with_dict("{'descr': '<f4', 'fortran_order': 0, 'shape': (3, 4), }"),
              "depth.npy: malformed .npy header: fortran_order must be True or False");
    EXPECT_EQ(with_dict("{'descr': '<f4', 'fortran_order': False, 'shape': [3, 4], }"),
              "depth.npy: malformed .npy header: expected '('");
    EXPECT_EQ(with_dict("{'descr': '<f4', 'fortran_order': False, 'shape': (3, -4), }"),
              "depth.npy: malformed .npy header: shape must be a tuple of integers");
    EXPECT_EQ(with_dict("{'descr': '<f4', 'descr': '<f4', 'fortran_order': False, 'shape': (3, 4)}"),
              "depth.npy: malformed .npy header: duplicate key 'descr'");
    EXPECT_EQ(with_dict("{'descr': '<f4', 'fortran_order': False, 'shape': (3, 4)} x"),
              "depth.npy: malformed .npy header: text after the closing '}'");
    EXPECT_EQ(with_dict("['descr']"), "depth.npy: malformed .npy header: expected '{'");
}

TEST(ReadNpy, FileErrorsStartWithThePath) {
    TempDir dir;
    const std::string path = dir.write("bad.npy", npy_bytes("<i8", false, "(3, 4)", std::string(96, '\0')));
    EXPECT_EQ(error_of([&] { read_depth(path); }), path + ": unsupported dtype '<i8' (use float32, float64 or uint16)");
}

TEST(ReadNpy, HeaderGivesDtypeOrderShapeAndDataOffset) {
    const std::string bytes = npy_bytes("|u1", true, "(3, 4, 3)", std::string(36, '\0'));
    const NpyHeader h = parse_npy_header(bytes, "x.npy");
    EXPECT_EQ(h.descr, "|u1");
    EXPECT_TRUE(h.fortran_order);
    EXPECT_EQ(h.shape, (std::vector<std::uint64_t>{3, 4, 3}));
    EXPECT_EQ(h.data_offset, bytes.size() - 36);
    EXPECT_EQ(h.data_offset % 64, 0u);  // NumPy aligns the data
}

TEST(ReadNpy, HeaderNeedsOnlyTheFilesBeginning) {
    const std::string bytes = npy_bytes("<f4", false, "(3000, 4000)", "");
    EXPECT_EQ(parse_npy_header(bytes, "x.npy").shape, (std::vector<std::uint64_t>{3000, 4000}));
}

// ---- RGB .npy --------------------------------------------------------------------------------

std::uint8_t channel_value(int r, int c, int k) {
    return static_cast<std::uint8_t>(100 * k + 10 * r + c);
}

// A 3 x 4 x 3 uint8 array's bytes in C or Fortran order.
std::string rgb_npy(bool fortran) {
    std::string data;
    if (fortran) {
        for (int k = 0; k < 3; ++k)
            for (int c = 0; c < 4; ++c)
                for (int r = 0; r < 3; ++r) data += static_cast<char>(channel_value(r, c, k));
    } else {
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 4; ++c)
                for (int k = 0; k < 3; ++k) data += static_cast<char>(channel_value(r, c, k));
    }
    return npy_bytes("|u1", fortran, "(3, 4, 3)", data);
}

void expect_channels(const RgbImage& rgb) {
    ASSERT_EQ(rgb.data.type(), CV_8UC3);
    ASSERT_EQ(rgb.rows(), 3);
    ASSERT_EQ(rgb.cols(), 4);
    const RgbView v = rgb.view();
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 4; ++c)
            for (int k = 0; k < 3; ++k) EXPECT_EQ(v.at(r, c, k), channel_value(r, c, k)) << r << c << k;
}

TEST(ReadNpyRgb, Uint8InCOrderKeepsTheChannelOrder) {
    TempDir dir;
    expect_channels(read_rgb(dir.write("rgb.npy", rgb_npy(false))));
}

TEST(ReadNpyRgb, Uint8InFortranOrder) {
    TempDir dir;
    expect_channels(read_rgb(dir.write("rgb.npy", rgb_npy(true))));
}

TEST(ReadNpyRgb, IsRecognisedByItsMagicWhateverItsName) {
    TempDir dir;
    expect_channels(read_rgb(dir.write("rgb.png", rgb_npy(false))));
}

std::string rgb_npy_error(const std::string& bytes) {
    return error_of([&] { parse_npy_rgb(bytes, "rgb.npy"); });
}

TEST(ReadNpyRgb, RejectsOtherDtypesNamingThem) {
    EXPECT_EQ(rgb_npy_error(npy_bytes("<f4", false, "(3, 4, 3)", std::string(144, '\0'))),
              "rgb.npy: unsupported dtype '<f4' (rgb must be uint8)");
    EXPECT_EQ(rgb_npy_error(npy_bytes("<u2", false, "(3, 4, 3)", std::string(72, '\0'))),
              "rgb.npy: unsupported dtype '<u2' (rgb must be uint8)");
}

TEST(ReadNpyRgb, RejectsShapesThatAreNotThreeChannels) {
    EXPECT_EQ(rgb_npy_error(npy_bytes("|u1", false, "(3, 4)", std::string(12, '\0'))),
              "rgb.npy: shape (3, 4) is not (rows, columns, 3) (rgb must be H x W x 3)");
    EXPECT_EQ(rgb_npy_error(npy_bytes("|u1", false, "(3, 4, 4)", std::string(48, '\0'))),
              "rgb.npy: shape (3, 4, 4) is not (rows, columns, 3) (rgb must be H x W x 3)");
}

TEST(ReadNpyRgb, RejectsTruncatedAndEmptyArrays) {
    const std::string bytes = rgb_npy(false);
    EXPECT_EQ(rgb_npy_error(bytes.substr(0, bytes.size() - 1)),
              "rgb.npy: data is 35 bytes but shape (3, 4, 3) of '|u1' needs 36");
    EXPECT_EQ(rgb_npy_error(bytes.substr(0, 30)), "rgb.npy: truncated .npy header");
    EXPECT_EQ(rgb_npy_error(npy_bytes("|u1", false, "(0, 4, 3)", "")), "rgb.npy: empty array, shape (0, 4, 3)");
    EXPECT_EQ(rgb_npy_error(npy_bytes("|u1", false, "(200000000, 200000000, 3)", std::string(9, '\0'))),
              "rgb.npy: absurd shape (200000000, 200000000, 3)");
}

TEST(ReadNpyRgb, FileErrorsStartWithThePath) {
    TempDir dir;
    const std::string path = dir.write("rgb.npy", npy_bytes("|u1", false, "(3, 4)", std::string(12, '\0')));
    EXPECT_EQ(error_of([&] { read_rgb(path); }),
              path + ": shape (3, 4) is not (rows, columns, 3) (rgb must be H x W x 3)");
}

// ---- image headers and the pixel budget ---------------------------------------------------

std::string be32(std::uint32_t v) {
    return {static_cast<char>(v >> 24), static_cast<char>(v >> 16), static_cast<char>(v >> 8), static_cast<char>(v)};
}

// A PNG's signature and IHDR chunk (CRC not checked by the header reader), then `rest`.
std::string png_declaring(std::uint32_t width, std::uint32_t height, int bits, int colour, const std::string& rest) {
    return std::string("\x89PNG\r\n\x1a\n", 8) + be32(13) + "IHDR" + be32(width) + be32(height) +
           static_cast<char>(bits) + static_cast<char>(colour) + std::string(3, '\0') + be32(0) + rest;
}

// A little-endian classic TIFF whose one directory holds the given (tag, LONG value) entries.
std::string tiff_declaring(const std::vector<std::pair<std::uint16_t, std::uint32_t>>& tags) {
    std::string out = std::string("II*\0", 4) + raw(std::vector<std::uint32_t>{8});
    out += raw(std::vector<std::uint16_t>{static_cast<std::uint16_t>(tags.size())});
    for (const auto& [tag, value] : tags)
        out += raw(std::vector<std::uint16_t>{tag, 4}) + raw(std::vector<std::uint32_t>{1, value});
    return out + raw(std::vector<std::uint32_t>{0});
}

TEST(ImageHeader, GivesTheDeclaredSizeOfEveryFormatWithoutDecoding) {
    TempDir dir;
    cv::Mat depth16(30, 40, CV_16UC1, cv::Scalar(600)), depth32(30, 40, CV_32FC1, cv::Scalar(0.6)),
        colour(30, 40, CV_8UC3, cv::Scalar(1, 2, 3));
    setenv("OPENCV_IO_ENABLE_OPENEXR", "1", 0);
    ASSERT_TRUE(cv::imwrite(dir.path("d.png"), depth16));
    ASSERT_TRUE(cv::imwrite(dir.path("d.tiff"), depth32));
    ASSERT_TRUE(cv::imwrite(dir.path("d.exr"), depth32));
    ASSERT_TRUE(cv::imwrite(dir.path("c.jpg"), colour));
    dir.write("d.npy", npy_bytes("<f4", false, "(30, 40)", std::string(4800, '\0')));
    for (const auto& [name, format] : std::vector<std::pair<std::string, std::string>>{
             {"d.png", "PNG"}, {"d.tiff", "TIFF"}, {"d.exr", "EXR"}, {"c.jpg", "JPEG"}, {"d.npy", ".npy"}}) {
        const ImageHeader h = read_image_header(dir.path(name));
        EXPECT_EQ(h.format, format) << name;
        EXPECT_EQ(h.width, 40u) << name;
        EXPECT_EQ(h.height, 30u) << name;
        EXPECT_GE(h.decoded_bytes, 30u * 40u * 2u) << name;
    }
}

TEST(ImageHeader, ReadsBigEndianAndBigTiff) {
    TempDir dir;
    // MM, 42, directory at 8: two SHORT entries (width 300, height 200).
    std::string mm = std::string("MM\0*", 4) + be32(8) + std::string("\0\2", 2);
    mm += std::string("\1\0\0\3", 4) + be32(1) + std::string("\1\x2c\0\0", 4);
    mm += std::string("\1\1\0\3", 4) + be32(1) + std::string("\0\xc8\0\0", 4) + be32(0);
    EXPECT_EQ(read_image_header(dir.write("mm.tiff", mm)).width, 300u);
    EXPECT_EQ(read_image_header(dir.path("mm.tiff")).height, 200u);
    // BigTIFF (43), 8-byte offsets and counts, 20-byte entries with LONG8 values.
    std::string big =
        std::string("II+\0", 4) + raw(std::vector<std::uint16_t>{8, 0}) + raw(std::vector<std::uint64_t>{16});
    big += raw(std::vector<std::uint64_t>{2});
    big += raw(std::vector<std::uint16_t>{256, 16}) + raw(std::vector<std::uint64_t>{1, 5000});
    big += raw(std::vector<std::uint16_t>{257, 16}) + raw(std::vector<std::uint64_t>{1, 7000});
    const ImageHeader h = read_image_header(dir.write("big.tiff", big + raw(std::vector<std::uint64_t>{0})));
    EXPECT_EQ(h.width, 5000u);
    EXPECT_EQ(h.height, 7000u);
}

TEST(ImageHeader, RefusesUnknownFormatsAndTruncatedHeaders) {
    TempDir dir;
    const auto error = [&](const std::string& name, const std::string& bytes) {
        return error_of([&] { read_image_header(dir.write(name, bytes)); });
    };
    EXPECT_EQ(
        error("x.bmp", "BM......"),
        dir.path("x.bmp") + ": not an image graspfind reads (PNG, JPEG, TIFF, EXR or .npy, told by their first bytes)");
    EXPECT_EQ(error("x.png", png_declaring(10, 10, 16, 0, "").substr(0, 20)),
              dir.path("x.png") + ": truncated or malformed PNG header (no IHDR)");
    EXPECT_EQ(error("z.png", png_declaring(0, 10, 16, 0, "")),
              dir.path("z.png") + ": malformed PNG header: declares 0 x 10 pixels");
    EXPECT_EQ(error("x.tiff", std::string("II*\0", 4) + raw(std::vector<std::uint32_t>{4096})),
              dir.path("x.tiff") + ": truncated TIFF (no image directory)");
    // libtiff decodes the first of two widths; a header that read another would misguide the budget.
    EXPECT_EQ(error("twice.tiff", tiff_declaring({{256, 8}, {257, 6}, {258, 32}, {256, 192}})),
              dir.path("twice.tiff") + ": malformed TIFF image directory (tag 256 appears twice)");
    EXPECT_EQ(error("x.jpg", "\xFF\xD8\xFF\xE0\x00\x10JFIF"),
              dir.path("x.jpg") + ": truncated or malformed JPEG (no frame header)");
    EXPECT_EQ(error("x.exr", std::string("\x76\x2F\x31\x01\x02\0\0\0channels\0chlist\0", 24)),
              dir.path("x.exr") + ": truncated or malformed EXR header (no dataWindow in its first 1 MiB)");
    EXPECT_EQ(error("x.npy", npy_bytes("<f4", false, "(3, 4)", "").substr(0, 30)),
              dir.path("x.npy") + ": truncated .npy header");
}

TEST(PixelBudget, APngBombIsRefusedBeforeDecodingNamingItsSizeAndTheBudget) {
    TempDir dir;
    const std::string path = dir.write("bomb.png", png_declaring(20000, 20000, 16, 0, std::string(1000, '\0')));
    EXPECT_EQ(error_of([&] { read_depth(path); }),
              path +
                  ": PNG declares 20000 x 20000 = 400000000 pixels, over the pixel budget of 50000000 "
                  "(max_pixels, --max-pixels)");
    EXPECT_EQ(error_of([&] { read_rgb(path); }).rfind(path + ": PNG declares 20000 x 20000 = 400000000 pixels", 0), 0u);
}

TEST(PixelBudget, ALargeImageOfAlmostNothingIsADecompressionBomb) {
    TempDir dir;
    // 25 megapixels, inside the budget, but 50 MB of 16-bit pixels and 1.1 GB of work from a file of about 1 KB.
    const std::string path = dir.write("bomb.png", png_declaring(5000, 5000, 16, 0, std::string(1000, '\0')));
    const std::string e = error_of([&] { read_depth(path); });
    EXPECT_EQ(e.rfind(path + ": PNG declares 5000 x 5000 pixels, 1096 MiB to decode and search from a file of 1033 "
                             "bytes: refused as a decompression bomb",
                      0),
              0u)
        << e;
    // The same declared size in a file of a bomb_ratio-th of that is fine (as far as the header goes).
    const ImageHeader h{"PNG", 5000, 5000, 50'000'000};
    const std::uint64_t needs = 50'000'000 + 25'000'000 * depth_work_bytes_per_pixel;
    const auto file_for = [](std::uint64_t bytes) { return (bytes + bomb_ratio - 1) / bomb_ratio; };  // the least
    const auto check = [&](std::uint64_t file_bytes, std::uint64_t work) {
        return error_of([&] { check_image_budget(h, file_bytes, Config{}.max_pixels, "x.png", work); });
    };
    EXPECT_EQ(check(file_for(needs), depth_work_bytes_per_pixel), "");
    EXPECT_NE(check(file_for(needs) - 1000, depth_work_bytes_per_pixel), "");
    // As colour it needs only the RGB copy besides decoding.
    EXPECT_EQ(check(file_for(50'000'000 + 25'000'000 * rgb_work_bytes_per_pixel), rgb_work_bytes_per_pixel), "");
    // Under the floor, any file size passes: a 1920 x 1200 16-bit PNG from 100 bytes.
    EXPECT_EQ(error_of([&] {
                  check_image_budget({"PNG", 1920, 1200, 1920 * 1200 * 2}, 100, Config{}.max_pixels, "x.png",
                                     depth_work_bytes_per_pixel);
              }),
              "");
}

TEST(PixelBudget, TiffNpyAndTilesAreCountedToo) {
    TempDir dir;
    const std::string tiff = dir.write("bomb.tiff", tiff_declaring({{256, 32767}, {257, 32767}, {258, 16}}));
    EXPECT_EQ(
        error_of([&] { read_depth(tiff); }).rfind(tiff + ": TIFF declares 32767 x 32767 = 1073676289 pixels, over", 0),
        0u);
    // A 100 x 100 image whose one tile is 8192 x 8192 float pixels: OpenCV would allocate the tile.
    const std::string tiled =
        dir.write("tiled.tiff", tiff_declaring({{256, 100}, {257, 100}, {258, 32}, {322, 8192}, {323, 8192}}));
    EXPECT_NE(error_of([&] { read_depth(tiled); }).find("decompression bomb"), std::string::npos);
    const std::string npy = dir.write("bomb.npy", npy_bytes("<f4", false, "(30000, 30000)", std::string(100, '\0')));
    EXPECT_EQ(
        error_of([&] { read_depth(npy); }).rfind(npy + ": .npy declares 30000 x 30000 = 900000000 pixels, over", 0),
        0u);
}

TEST(PixelBudget, MaxPixelsIsTheBudget) {
    TempDir dir;
    ASSERT_TRUE(cv::imwrite(dir.path("d.png"), cv::Mat(30, 40, CV_16UC1, cv::Scalar(600))));
    EXPECT_EQ(read_depth(dir.path("d.png"), std::nullopt, 1200).rows(), 30);
    EXPECT_EQ(error_of([&] { read_depth(dir.path("d.png"), std::nullopt, 1199); }),
              dir.path("d.png") +
                  ": PNG declares 40 x 30 = 1200 pixels, over the pixel budget of 1199 (max_pixels, --max-pixels)");
    EXPECT_NE(error_of([&] { read_rgb(dir.path("d.png"), 1199); }), "");
}

// ---- camera and config JSON ------------------------------------------------------------------

TEST(CameraJson, ReadsAllFourFields) {
    const Camera c = camera_from_json(Json::parse(R"({"fx": 500, "fy": 501.5, "cx": 99.5, "cy": 79.5})"));
    EXPECT_EQ(c.fx, 500.0);
    EXPECT_EQ(c.fy, 501.5);
    EXPECT_EQ(c.cx, 99.5);
    EXPECT_EQ(c.cy, 79.5);
    const Camera back = camera_from_json(to_json(c));
    EXPECT_EQ(back.fy, 501.5);
}

TEST(CameraJson, NamesAMissingField) {
    EXPECT_EQ(error_of([] { camera_from_json(Json::parse(R"({"fx": 500, "fy": 500, "cx": 1})")); }),
              "camera: cy is missing");
}

TEST(CameraJson, NamesANonNumericField) {
    EXPECT_EQ(error_of([] { camera_from_json(Json::parse(R"({"fx": "500", "fy": 500, "cx": 1, "cy": 1})")); }),
              "camera: fx must be a number, got \"500\"");
    EXPECT_EQ(error_of([] { camera_from_json(Json::parse(R"({"fx": 500, "fy": true, "cx": 1, "cy": 1})")); }),
              "camera: fy must be a number, got true");
}

TEST(CameraJson, NamesAnUnknownKeyAndRejectsNonObjects) {
    EXPECT_TRUE(
        starts_with(error_of([] { camera_from_json(Json::parse(R"({"fx": 1, "fy": 1, "cx": 1, "cy": 1, "k1": 0})")); }),
                    "camera: unknown key 'k1' in a camera (expected fx, fy, cx, cy [, width, height]; or K"));
    EXPECT_TRUE(
        starts_with(error_of([] { camera_from_json(Json::parse("[1, 2, 3, 4]")); }), "camera: expected an object"));
}

TEST(CameraJson, ValidatesTheFocalLength) {
    EXPECT_EQ(error_of([] { camera_from_json(Json::parse(R"({"fx": -5, "fy": 500, "cx": 1, "cy": 1})")); }),
              "camera: fx must be positive and finite, got -5");
}

TEST(CameraJson, FileErrorsStartWithThePath) {
    TempDir dir;
    const std::string bad = dir.write("cam.json", R"({"fx": 500, "fy": 500, "cx": 1})");
    EXPECT_EQ(error_of([&] { read_camera(bad); }), bad + ": camera: cy is missing");
    const std::string broken = dir.write("broken.json", "{\"fx\": 500,");
    EXPECT_TRUE(starts_with(error_of([&] { read_camera(broken); }), broken + ": not valid JSON"));
    EXPECT_EQ(error_of([&] { read_camera(dir.path("none.json")); }), dir.path("none.json") + ": no such file");
    const std::string good = dir.write("good.json", R"({"fx": 500, "fy": 500, "cx": 1, "cy": 2})");
    EXPECT_EQ(read_camera(good).cy, 2.0);
}

// A Config with every field away from its default.
Config unusual_config() {
    Config c;
    c.edge_threshold = 0.02;
    c.antipodal_tolerance = 0.25;
    c.friction_coef = 0.6;
    c.max_opening_m = 0.12;
    c.min_width_m = 0.006;
    c.max_opening_px = 100.0;
    c.min_width_px = 5.0;
    c.flatness_tolerance_m = 0.005;
    c.contact_length_m = 0.02;
    c.contact_length_px = 9.0;
    c.max_surface_slope = 0.7;
    c.object_test = ObjectTest::color;
    c.object_hues = {{350.0, 10.0}, {100.5, 140.0}};
    c.min_saturation = 0.4;
    c.min_value = 0.2;
    c.foreground_min_height_m = 0.02;
    c.similarity_radius_m = 0.04;
    c.similarity_radius_px = 30.0;
    c.similarity_angle_tolerance = 0.3;
    c.similarity_width_tolerance_m = 0.02;
    c.similarity_width_tolerance_px = 10.0;
    c.range_weight = 0.5;
    c.grasps_per_object = 3;
    c.min_object_area_px = 40;
    c.max_object_size_m = 0.5;
    c.max_object_size_px = 300.0;
    c.container_wall_m = 0.03;
    c.max_pixels = 1'000'000;
    c.finger_pad_width_m = 0.03;
    c.finger_thickness_m = 0.01;
    c.finger_depth_m = 0.02;
    c.finger_length_m = 0.08;
    c.palm_width_m = 0.15;
    c.approach_distance_m = 0.2;
    c.min_closing_depth_m = 0.007;
    c.clearance_margin_m = 0.008;
    c.lateral_margin_m = 0.003;
    c.finger_pad_width_px = 20.0;
    c.finger_thickness_px = 6.0;
    c.clearance_margin_px = 5.0;
    c.require_clearance = true;  // the default is false
    return c;
}

TEST(ConfigJson, RoundTripKeepsEveryField) {
    const Config c = unusual_config();
    const Json j = to_json(c);
    const Json defaults = to_json(Config{});
    ASSERT_EQ(j.size(), defaults.size());
    for (const auto& item : defaults.items()) EXPECT_NE(j.at(item.key()), item.value()) << item.key() << " not changed";
    const Config back = config_from_json(j);
    EXPECT_EQ(to_json(back), j);
    EXPECT_EQ(back.object_test, ObjectTest::color);
    ASSERT_EQ(back.object_hues.size(), 2u);
    EXPECT_EQ(back.object_hues[1].lo_deg, 100.5);
    EXPECT_EQ(back.min_object_area_px, 40);
}

TEST(ConfigJson, WritesEveryFieldByItsCppName) {
    const Json j = to_json(Config{});
    EXPECT_EQ(j.at("edge_threshold"), 0.0075);
    EXPECT_EQ(j.at("object_test"), "foreground");
    EXPECT_EQ(j.at("object_hues"), Json::parse("[[345.0, 15.0], [15.0, 40.0], [40.0, 70.0]]"));
    EXPECT_EQ(j.at("grasps_per_object"), 2);
    EXPECT_EQ(j.at("max_pixels"), 50'000'000);
    EXPECT_EQ(j.size(), 41u);  // every field of Config: update with it
}

TEST(ConfigJson, MissingKeysKeepTheDefaults) {
    const Config c = config_from_json(Json::parse(R"({"edge_threshold": 0.03, "object_test": "color"})"));
    EXPECT_EQ(c.edge_threshold, 0.03);
    EXPECT_EQ(c.object_test, ObjectTest::color);
    Json expected = to_json(Config{});
    expected["edge_threshold"] = 0.03;
    expected["object_test"] = "color";
    EXPECT_EQ(to_json(c), expected);
    EXPECT_EQ(to_json(config_from_json(Json::object())), to_json(Config{}));
}

TEST(ConfigJson, NamesAnUnknownKey) {
    EXPECT_EQ(error_of([] { config_from_json(Json::parse(R"({"edge_treshold": 0.03})")); }),
              "config: unknown key 'edge_treshold'");
}

TEST(ConfigJson, NamesAFieldOfTheWrongType) {
    EXPECT_EQ(error_of([] { config_from_json(Json::parse(R"({"edge_threshold": "0.03"})")); }),
              "config: edge_threshold must be a number, got \"0.03\"");
    EXPECT_EQ(error_of([] { config_from_json(Json::parse(R"({"grasps_per_object": 2.5})")); }),
              "config: grasps_per_object must be an integer, got 2.5");
    EXPECT_EQ(error_of([] { config_from_json(Json::parse(R"({"min_object_area_px": 1e12})")); }),
              "config: min_object_area_px must be an integer, got 1000000000000.0");
    EXPECT_EQ(error_of([] { config_from_json(Json::parse(R"({"min_object_area_px": 10000000000000})")); }),
              "config: min_object_area_px is out of range, got 10000000000000");
    EXPECT_EQ(error_of([] { config_from_json(Json::parse(R"({"object_test": "rgb"})")); }),
              "config: object_test must be \"color\" or \"foreground\", got \"rgb\"");
    EXPECT_EQ(error_of([] { config_from_json(Json::parse(R"({"object_hues": [[1, 2, 3]]})")); }),
              "config: object_hues must be a list of [lo_deg, hi_deg] pairs, got [1,2,3]");
    EXPECT_TRUE(starts_with(error_of([] { config_from_json(Json::parse("[]")); }), "config: expected an object"));
}

TEST(ConfigJson, IsValidatedAfterLoading) {
    EXPECT_EQ(error_of([] { config_from_json(Json::parse(R"({"edge_threshold": -1})")); }),
              "config: edge_threshold must be positive and finite (metres per pixel), got -1");
    EXPECT_EQ(error_of([] { config_from_json(Json::parse(R"({"object_hues": [[0, 400]]})")); }),
              "config: object_hues hi_deg must be in [0, 360], got 400");
}

TEST(ConfigJson, FileErrorsStartWithThePath) {
    TempDir dir;
    const std::string path = dir.write("cfg.json", R"({"edge_treshold": 1})");
    EXPECT_EQ(error_of([&] { read_config(path); }), path + ": config: unknown key 'edge_treshold'");
    EXPECT_EQ(read_config(dir.write("ok.json", R"({"range_weight": 2})")).range_weight, 2.0);
}

// ---- grasps ----------------------------------------------------------------------------------

Grasp horizontal_grasp() {
    Grasp g;
    g.center = {40.0, 30.0};
    g.angle = M_PI / 2;  // closes horizontally on screen
    g.width_px = 40.0;
    g.p1 = {20, 30};
    g.p2 = {60, 30};
    g.score = 12.5;
    g.support = 12;
    g.object_id = 1;
    g.depth = 0.55;
    return g;
}

TEST(GraspJson, HasEveryFieldAndMetricOnesOnlyWhenPresent) {
    Grasp g = horizontal_grasp();
    g.quality = 0.25;
    Json j = to_json(std::vector<Grasp>{g});
    ASSERT_EQ(j.size(), 1u);
    EXPECT_EQ(j[0], Json::parse(R"({"center": [40.0, 30.0], "angle": 1.5707963267948966, "width_px": 40.0,
                                    "p1": [20, 30], "p2": [60, 30], "score": 12.5, "quality": 0.25,
                                    "support": 12, "object_id": 1, "depth": 0.55})"));
    g.width_m = 0.044;
    Eigen::Matrix4d pose = Eigen::Matrix4d::Identity();
    pose(0, 3) = 0.1;
    pose(2, 3) = 0.55;
    g.pose = pose;
    j = to_json(g);
    EXPECT_EQ(j.at("width_m"), 0.044);
    EXPECT_EQ(j.at("pose"), Json::parse("[[1.0, 0.0, 0.0, 0.1], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.55],"
                                        " [0.0, 0.0, 0.0, 1.0]]"));
    EXPECT_EQ(j.at("position"), Json::parse("[0.1, 0.0, 0.55]"));
    EXPECT_EQ(j.at("quaternion"), Json::parse("[0.0, 0.0, 0.0, 1.0]"));
    EXPECT_FALSE(j.contains("pose_world"));
    Eigen::Matrix4d looking_down = Eigen::Matrix4d::Identity();
    looking_down.topLeftCorner<3, 3>() = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
    g.pose_world = looking_down * pose;
    j = to_json(g);
    EXPECT_EQ(j.at("quaternion_world"), Json::parse("[1.0, 0.0, 0.0, 0.0]"));  // a half turn about x
    EXPECT_EQ(j.at("position_world"), Json::parse("[0.1, 0.0, -0.55]"));
}

// ---- issue 14: the camera's forms, the grasps document and poses ----------------------------

TEST(CameraJson, ReadsRosCameraInfoRowByRowWithItsSize) {
    const Camera c = camera_from_json(Json::parse(
        R"({"header": {}, "width": 640, "height": 480, "distortion_model": "plumb_bob", "D": [0, 0, 0, 0, 0],
            "K": [500, 0, 319.5, 0, 510, 239.5, 0, 0, 1], "R": [1, 0, 0, 0, 1, 0, 0, 0, 1]})"));
    EXPECT_EQ(c.fx, 500.0);
    EXPECT_EQ(c.fy, 510.0);
    EXPECT_EQ(c.cx, 319.5);
    EXPECT_EQ(c.cy, 239.5);
    EXPECT_EQ(c.width, 640);
    EXPECT_EQ(c.height, 480);
}

TEST(CameraJson, ReadsOpen3dColumnByColumnAndRealSense) {
    const Camera o = camera_from_json(
        Json::parse(R"({"width": 640, "height": 480, "intrinsic_matrix": [500, 0, 0, 0, 510, 0, 319.5, 239.5, 1]})"));
    EXPECT_EQ(o.fy, 510.0);
    EXPECT_EQ(o.cx, 319.5);
    const Camera r = camera_from_json(Json::parse(
        R"({"width": 640, "height": 480, "ppx": 319.5, "ppy": 239.5, "fx": 500, "fy": 510,
            "model": "distortion.inverse_brown_conrady", "coeffs": [0, 0, 0, 0, 0]})"));
    EXPECT_EQ(r.cx, 319.5);
    EXPECT_EQ(r.cy, 239.5);
    EXPECT_EQ(r.fy, 510.0);
}

TEST(CameraJson, NamesAMissingKABadKAndDistortion) {
    EXPECT_EQ(error_of([] { camera_from_json(Json::parse(R"({"width": 640})"), CameraForm::camera_info); }),
              "camera: K is missing (sensor_msgs/CameraInfo's K, or k in ROS 2)");
    EXPECT_EQ(error_of([] { camera_from_json(Json::parse(R"({"K": [1, 2, 3]})")); }),
              "camera: K must be 3x3 (9 numbers or 3 rows of 3), got 3 numbers");
    EXPECT_EQ(error_of([] { camera_from_json(Json::parse(R"({"k": [0, 0, 1, 0, 5, 1, 0, 0, 1]})")); }),
              "camera: k[0][0] (fx) must be positive and finite");
    EXPECT_TRUE(starts_with(
        error_of([] {
            camera_from_json(
                Json::parse(R"({"K": [5, 0, 1, 0, 5, 1, 0, 0, 1], "D": [0.1], "distortion_model": "plumb_bob"})"));
        }),
        "camera: D (distortion model plumb_bob) is not zero; graspfind takes undistorted images"));
}

TEST(CameraSize, MismatchWithTheDepthIsNamed) {
    const std::vector<float> depth(12, 0.5f);
    Camera camera{500, 500, 1.5, 1, 640, 480};
    EXPECT_EQ(error_of([&] { check_inputs(view_of(depth, 3, 4), RgbView{}, camera, Config{}); }),
              "camera: intrinsics of a 640 x 480 image, but depth has shape (3, 4)");
    camera.width = 4;
    camera.height = 3;
    EXPECT_EQ(error_of([&] { check_inputs(view_of(depth, 3, 4), RgbView{}, camera, Config{}); }), "");
}

TEST(GraspsDocument, IsVersionedAndCarriesTheCameraAndItsPose) {
    const Json doc = grasps_document({horizontal_grasp()}, 60, 80, Camera{500, 500, 39.5, 29.5},
                                     Eigen::Matrix4d(Eigen::Matrix4d::Identity()), Json{{"depth", "d.png"}});
    EXPECT_EQ(doc.at("schema"), "graspfind.grasps");
    EXPECT_EQ(doc.at("schema_version"), 1);
    EXPECT_EQ(doc.at("rows"), 60);
    EXPECT_EQ(doc.at("camera").at("fx"), 500.0);
    EXPECT_EQ(doc.at("camera_pose")[3], Json::parse("[0.0, 0.0, 0.0, 1.0]"));
    EXPECT_EQ(doc.at("source").at("depth"), "d.png");
    EXPECT_EQ(doc.at("grasps").size(), 1u);
}

TEST(PoseJson, ReadsAMatrixOrPositionAndQuaternionAndNamesBadOnes) {
    const Eigen::Matrix4d a = pose_from_json(
        Json::parse("[[1, 0, 0, 0.1], [0, -1, 0, 0.2], [0, 0, -1, 0.6], [0, 0, 0, 1]]"), "--camera-pose");
    const Eigen::Matrix4d b =
        pose_from_json(Json::parse(R"({"position": [0.1, 0.2, 0.6], "quaternion": [1, 0, 0, 0]})"), "--camera-pose");
    EXPECT_EQ(a, b);
    EXPECT_TRUE(starts_with(error_of([] { pose_from_json(Json::parse("[[1, 0], [0, 1]]"), "--camera-pose"); }),
                            "--camera-pose: a 4x4 pose needs 4 rows"));
    EXPECT_TRUE(starts_with(
        error_of([] { pose_from_json(Json::parse("[[2, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]"), "T"); }),
        "T: not a rigid transform"));
    EXPECT_TRUE(starts_with(error_of([] { pose_from_json(Json::parse(R"({"position": [0, 0, 0]})"), "T"); }),
                            "T: expected a 4x4 matrix"));
    EXPECT_EQ(read_pose(R"({"position": [0.1, 0.2, 0.6], "quaternion": [1, 0, 0, 0]})", "p"), a);
}

// ---- drawing ---------------------------------------------------------------------------------

bool is_colour(const cv::Mat& rgb, int u, int v, int r, int g, int b) {
    const cv::Vec3b p = rgb.at<cv::Vec3b>(v, u);
    return p[0] == r && p[1] == g && p[2] == b;
}

TEST(DrawGraspsIo, JawsAreRedAndTheCentreGreen) {
    const cv::Mat grey(60, 80, CV_8UC3, cv::Scalar(128, 128, 128));
    const cv::Mat out = draw_grasps(grey, std::vector<Grasp>{horizontal_grasp()});
    ASSERT_EQ(out.type(), CV_8UC3);
    ASSERT_EQ(out.size(), grey.size());
    // Jaws: vertical segments through p1 = (20, 30) and p2 = (60, 30), 0.4 x 40 = 16 px long.
    for (int dv : {-7, -3, 0, 3, 7}) {
        EXPECT_TRUE(is_colour(out, 20, 30 + dv, 255, 0, 0)) << dv;
        EXPECT_TRUE(is_colour(out, 60, 30 + dv, 255, 0, 0)) << dv;
    }
    EXPECT_TRUE(is_colour(out, 20, 30 - 12, 128, 128, 128));  // no longer than that
    EXPECT_TRUE(is_colour(out, 30, 30, 255, 0, 0));           // the thin line between the contacts
    EXPECT_TRUE(is_colour(out, 30, 31, 255, 0, 0) || is_colour(out, 30, 31, 255, 255, 255));  // its halo
    EXPECT_TRUE(is_colour(out, 30, 34, 128, 128, 128));                                       // and thin
    EXPECT_TRUE(is_colour(out, 40, 30, 0, 200, 0));                                           // the centre
    EXPECT_TRUE(is_colour(out, 41, 31, 0, 200, 0));
    EXPECT_TRUE(is_colour(out, 5, 5, 128, 128, 128));     // the rest untouched
    EXPECT_TRUE(is_colour(grey, 40, 30, 128, 128, 128));  // the input too
}

TEST(DrawGraspsIo, JawsArePerpendicularToAVerticalClosing) {
    Grasp g = horizontal_grasp();
    g.angle = 0.0;  // closes vertically
    g.p1 = {40, 10};
    g.p2 = {40, 50};
    const cv::Mat out = draw_grasps(cv::Mat(60, 80, CV_8UC1, cv::Scalar(0)), std::vector<Grasp>{g});
    ASSERT_EQ(out.type(), CV_8UC3);
    EXPECT_TRUE(is_colour(out, 33, 10, 255, 0, 0));
    EXPECT_TRUE(is_colour(out, 47, 50, 255, 0, 0));
    EXPECT_TRUE(is_colour(out, 40, 30, 0, 200, 0));
}

TEST(DrawGraspsIo, JawsShowOnARedBlockThroughTheirWhiteHalo) {
    const cv::Mat red(60, 80, CV_8UC3, cv::Scalar(255, 0, 0));
    const cv::Mat out = draw_grasps(red, std::vector<Grasp>{horizontal_grasp()}, false);
    EXPECT_TRUE(is_colour(out, 20, 30, 255, 0, 0));      // the jaw itself
    EXPECT_TRUE(is_colour(out, 18, 30, 255, 255, 255));  // and its halo beside it
    EXPECT_TRUE(is_colour(out, 22, 30, 255, 255, 255));
}

TEST(DrawGraspsIo, NumbersTheGraspsByRankOnlyWhenAsked) {
    const cv::Mat grey(60, 80, CV_8UC3, cv::Scalar(128, 128, 128));
    const std::vector<Grasp> one{horizontal_grasp()};
    const cv::Mat plain = draw_grasps(grey, one, false), numbered = draw_grasps(grey, one, true);
    const cv::Rect label(5, 24, 12, 12);  // outside the first contact (20, 30), 9 px away from the second
    EXPECT_EQ(cv::countNonZero(plain(label).reshape(1) != 128), 0);
    EXPECT_GT(cv::countNonZero(numbered(label).reshape(1) != 128), 10);
}

TEST(DrawGraspsIo, OverlayPngReadsBackAsDrawn) {
    TempDir dir;
    const cv::Mat out =
        draw_grasps(cv::Mat(60, 80, CV_8UC3, cv::Scalar(128, 128, 128)), std::vector<Grasp>{horizontal_grasp()});
    write_png(dir.path("overlay.png"), out);
    const RgbImage back = read_rgb(dir.path("overlay.png"));
    EXPECT_EQ(back.view().at(30, 40, 1), 200);
    EXPECT_EQ(back.view().at(30, 40, 0), 0);
    EXPECT_EQ(back.view().at(27, 20, 0), 255);
    EXPECT_EQ(back.view().at(27, 20, 1), 0);
    const std::string e = error_of([&] { write_png(dir.path("no/such/dir/overlay.png"), out); });
    EXPECT_TRUE(starts_with(e, dir.path("no/such/dir/overlay.png") + ": cannot write")) << e;
}

TEST(DrawGraspsIo, DepthPictureIsBrightNearDarkFarAndBlackWithoutReading) {
    DepthImage d;
    d.data = cv::Mat(1, 3, CV_64FC1);
    d.data.at<double>(0, 0) = 0.55;
    d.data.at<double>(0, 1) = 0.6;
    d.data.at<double>(0, 2) = 0.0;
    const cv::Mat p = depth_picture(d);
    ASSERT_EQ(p.type(), CV_8UC3);
    const int near = p.at<cv::Vec3b>(0, 0)[0], far = p.at<cv::Vec3b>(0, 1)[0], none = p.at<cv::Vec3b>(0, 2)[0];
    EXPECT_GT(near, far);
    EXPECT_GT(far, 0);
    EXPECT_EQ(none, 0);
}

// The inked columns of a text panel: where some pixel is darker than mid-grey.
int rightmost_ink(const cv::Mat& panel) {
    int rightmost = -1;
    for (int r = 0; r < panel.rows; ++r) {
        for (int c = 0; c < panel.cols; ++c) {
            if (panel.at<cv::Vec3b>(r, c)[0] < 128) rightmost = std::max(rightmost, c);
        }
    }
    return rightmost;
}

TEST(TextPanelIo, WrapsLinesAtWordsToItsWidth) {
    const cv::Mat one = text_panel({"noise: 1.2 mm"}, 300);
    ASSERT_EQ(one.type(), CV_8UC3);
    EXPECT_EQ(one.cols, 300);
    EXPECT_GE(rightmost_ink(one), 0);
    std::string long_line = "search: 12 candidates; rejected:";
    for (int i = 0; i < 12; ++i) long_line += " antipodal 40;";
    const cv::Mat wrapped = text_panel({long_line}, 300);
    EXPECT_GT(wrapped.rows, 2 * one.rows);  // a row is one line's height: the line took three or more
    EXPECT_LT(rightmost_ink(wrapped), 300 - 4);
    const cv::Mat word = text_panel({std::string(200, 'x')}, 300);  // one word longer than a row is cut
    EXPECT_GT(word.rows, one.rows);
    EXPECT_LT(rightmost_ink(word), 300 - 4);
    const cv::Mat two = text_panel({"a", "", "b"}, 300);  // an empty line keeps its row
    EXPECT_GT(two.rows, 2 * one.rows);
    const cv::Mat none = text_panel({}, 300);
    EXPECT_EQ(none.rows, one.rows);
    EXPECT_EQ(rightmost_ink(none), -1);
}

TEST(TextPanelIo, NamesAWidthOutOfRange) {
    EXPECT_NE(error_of([] { text_panel({"x"}, 10); }).find("width"), std::string::npos);
    EXPECT_NE(error_of([] { text_panel({"x"}, 100000); }).find("width"), std::string::npos);
}

}  // namespace
}  // namespace graspfind
