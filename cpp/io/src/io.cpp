#include "graspfind/io.hpp"

#include "files.hpp"

#include "graspfind/image_header.hpp"
#include "graspfind/units.hpp"
#include "graspfind/geometry.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <mutex>
#include <new>
#include <sstream>
#include <stdexcept>
#include <tuple>
#include <utility>

namespace graspfind {
namespace {

using json = Json;
using io_detail::fail;
using io_detail::read_bytes;
using io_detail::require_file;

std::string lower_extension(const std::string& path) {
    std::string ext = std::filesystem::path(path).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return ext;
}

// A .npy by its extension or its magic; the errors of require_file.
bool is_npy(const std::string& path) {
    require_file(path);
    return lower_extension(path) == ".npy" || io_detail::read_at(path, 0, 6) == std::string("\x93NUMPY", 6);
}

// The header against the pixel budget and the bomb rule, before any decoding or allocation.
void check_declared_size(const std::string& path, long long max_pixels, std::uint64_t work_bytes_per_pixel) {
    check_image_budget(read_image_header(path), io_detail::file_size(path), max_pixels, path, work_bytes_per_pixel);
}

// libpng prints its own "libpng error: ..." to stderr before OpenCV gives up on a corrupt file;
// the error that matters is the one we throw, so stderr is muted while OpenCV decodes. Frames are
// decoded on several threads at once (graspfind_cli --threads), and file descriptor 2 is the
// process's: the first decoder in mutes it and the last one out restores it, under one lock, and
// write_stderr_line writes past the mute to the saved descriptor.
std::mutex quiet_mutex;
int quiet_depth = 0;   // decoders inside a QuietStderr
int quiet_saved = -1;  // the real stderr while muted

class QuietStderr {
public:
    QuietStderr() {
        const std::lock_guard<std::mutex> lock(quiet_mutex);
        if (quiet_depth++ > 0) return;
        std::fflush(stderr);
        quiet_saved = dup(STDERR_FILENO);
        const int null = open("/dev/null", O_WRONLY);
        if (quiet_saved >= 0 && null >= 0) dup2(null, STDERR_FILENO);
        if (null >= 0) close(null);
    }
    ~QuietStderr() {
        const std::lock_guard<std::mutex> lock(quiet_mutex);
        if (--quiet_depth > 0) return;
        std::fflush(stderr);
        if (quiet_saved >= 0) {
            dup2(quiet_saved, STDERR_FILENO);
            close(quiet_saved);
            quiet_saved = -1;
        }
    }
    QuietStderr(const QuietStderr&) = delete;
    QuietStderr& operator=(const QuietStderr&) = delete;
};

cv::Mat imread_or_fail(const std::string& path, const char* expected) {
    require_file(path);
    cv::Mat image;
    try {
        const QuietStderr quiet;
        image = cv::imread(path, cv::IMREAD_UNCHANGED);
    } catch (const cv::Exception& e) {
        if (e.code == cv::Error::StsNoMem) throw std::bad_alloc();  // out of memory is no bad input
        fail(path, std::string("cannot be decoded (") + e.err + ")");
    }
    if (image.empty()) fail(path, std::string("cannot be read as an image (expected ") + expected + ")");
    return image;
}

std::string depth_name(int depth) {
    switch (depth) {
        case CV_8U:
            return "8-bit";
        case CV_8S:
            return "8-bit signed";
        case CV_16U:
            return "16-bit";
        case CV_16S:
            return "16-bit signed";
        case CV_32S:
            return "32-bit integer";
        case CV_32F:
            return "32-bit float";
        case CV_64F:
            return "64-bit float";
        default:
            return "unusual";
    }
}

}  // namespace

cv::Mat io_detail::integer_depth_to_metres(const cv::Mat& units, std::optional<double> depth_scale, bool transposed) {
    CV_Assert(units.type() == CV_16UC1);
    Uint16DepthView raw{units.data, units.rows, units.cols, static_cast<std::ptrdiff_t>(units.step[0]), 2};
    if (transposed) raw = {units.data, units.cols, units.rows, 2, static_cast<std::ptrdiff_t>(units.step[0])};
    cv::Mat metres(raw.rows, raw.cols, CV_32FC1);
    depth_to_metres(raw, depth_scale.value_or(default_depth_scale), metres.ptr<float>());
    return metres;
}

void io_detail::require_no_depth_scale(const std::optional<double>& depth_scale, const std::string& name) {
    if (depth_scale) fail(name, "depth_scale applies only to 16-bit integer depth; this is float depth in metres");
}

namespace {

// ---- JSON ------------------------------------------------------------------------------------

std::string short_dump(const json& j) {
    std::string t = j.dump();
    if (t.size() > 40) t = t.substr(0, 37) + "...";
    return t;
}

double number_field(const json& j, const std::string& who, const std::string& key) {
    if (!j.is_number()) throw std::invalid_argument(who + ": " + key + " must be a number, got " + short_dump(j));
    return j.get<double>();
}

int integer_field(const json& j, const std::string& who, const std::string& key) {
    if (!j.is_number_integer()) {
        throw std::invalid_argument(who + ": " + key + " must be an integer, got " + short_dump(j));
    }
    if (j.is_number_unsigned() ? j.get<std::uint64_t>() > static_cast<std::uint64_t>(std::numeric_limits<int>::max())
                               : (j.get<std::int64_t>() > std::numeric_limits<int>::max() ||
                                  j.get<std::int64_t>() < std::numeric_limits<int>::min())) {
        throw std::invalid_argument(who + ": " + key + " is out of range, got " + short_dump(j));
    }
    return j.get<int>();
}

const std::vector<std::pair<const char*, double Config::*>>& double_fields() {
    static const std::vector<std::pair<const char*, double Config::*>> fields = {
        {"edge_threshold", &Config::edge_threshold},
        {"antipodal_tolerance", &Config::antipodal_tolerance},
        {"friction_coef", &Config::friction_coef},
        {"max_opening_m", &Config::max_opening_m},
        {"min_width_m", &Config::min_width_m},
        {"max_opening_px", &Config::max_opening_px},
        {"min_width_px", &Config::min_width_px},
        {"flatness_tolerance_m", &Config::flatness_tolerance_m},
        {"contact_length_m", &Config::contact_length_m},
        {"contact_length_px", &Config::contact_length_px},
        {"max_surface_slope", &Config::max_surface_slope},
        {"min_saturation", &Config::min_saturation},
        {"min_value", &Config::min_value},
        {"foreground_min_height_m", &Config::foreground_min_height_m},
        {"similarity_radius_m", &Config::similarity_radius_m},
        {"similarity_radius_px", &Config::similarity_radius_px},
        {"similarity_angle_tolerance", &Config::similarity_angle_tolerance},
        {"similarity_width_tolerance_m", &Config::similarity_width_tolerance_m},
        {"similarity_width_tolerance_px", &Config::similarity_width_tolerance_px},
        {"range_weight", &Config::range_weight},
        {"finger_pad_width_m", &Config::finger_pad_width_m},
        {"finger_thickness_m", &Config::finger_thickness_m},
        {"finger_depth_m", &Config::finger_depth_m},
        {"finger_length_m", &Config::finger_length_m},
        {"palm_width_m", &Config::palm_width_m},
        {"approach_distance_m", &Config::approach_distance_m},
        {"min_closing_depth_m", &Config::min_closing_depth_m},
        {"clearance_margin_m", &Config::clearance_margin_m},
        {"lateral_margin_m", &Config::lateral_margin_m},
        {"finger_pad_width_px", &Config::finger_pad_width_px},
        {"finger_thickness_px", &Config::finger_thickness_px},
        {"clearance_margin_px", &Config::clearance_margin_px},
        {"max_object_size_m", &Config::max_object_size_m},
        {"max_object_size_px", &Config::max_object_size_px},
        {"container_wall_m", &Config::container_wall_m},
    };
    return fields;
}

const std::vector<std::pair<const char*, int Config::*>>& int_fields() {
    static const std::vector<std::pair<const char*, int Config::*>> fields = {
        {"grasps_per_object", &Config::grasps_per_object},
        {"min_object_area_px", &Config::min_object_area_px},
        {"max_pixels", &Config::max_pixels},
    };
    return fields;
}

const std::vector<std::pair<const char*, ObjectTest>>& object_tests() {
    static const std::vector<std::pair<const char*, ObjectTest>> tests = {{"color", ObjectTest::color},
                                                                          {"foreground", ObjectTest::foreground}};
    return tests;
}

json parse_json_file(const std::string& path) {
    const std::string text = read_bytes(path);
    try {
        return json::parse(text);
    } catch (const nlohmann::json::parse_error& e) {
        fail(path, std::string("not valid JSON (") + e.what() + ")");
    }
}

cv::Point2d closing_direction(const Candidate& g) {
    const cv::Point2d d(g.p2.x() - g.p1.x(), g.p2.y() - g.p1.y());
    const double n = std::hypot(d.x, d.y);
    if (n > 0.0) return d / n;
    return {std::sin(g.angle), -std::cos(g.angle)};
}

// OpenCV drawing with 4 fractional bits, so sub-pixel centres land where they should.
constexpr int shift = 4;
cv::Point fixed(cv::Point2d p) {
    return {static_cast<int>(std::lround(p.x * (1 << shift))), static_cast<int>(std::lround(p.y * (1 << shift)))};
}

}  // namespace

DepthView DepthImage::view() const {
    if (data.empty()) return DepthView{};
    CV_Assert(data.isContinuous() && (data.type() == CV_32FC1 || data.type() == CV_64FC1));
    const auto elem = static_cast<std::ptrdiff_t>(data.elemSize());
    return DepthView{data.data, data.rows,
                     data.cols, static_cast<std::ptrdiff_t>(data.step[0]),
                     elem,      data.type() == CV_32FC1 ? DepthType::float32 : DepthType::float64};
}

RgbView RgbImage::view() const {
    if (data.empty()) return RgbView{};
    CV_Assert(data.type() == CV_8UC3);
    return RgbView{data.data, data.rows, data.cols, static_cast<std::ptrdiff_t>(data.step[0]), 3, 1};
}

DepthImage read_depth(const std::string& path, std::optional<double> depth_scale, long long max_pixels) {
    check_declared_size(path, max_pixels, depth_work_bytes_per_pixel);
    // Read once, at OpenCV's first EXR decode. Set once too: setenv beside another thread's getenv
    // (graspfind_cli --threads reads frames on several) is a data race; a static's initialisation is not.
    static const bool exr_enabled = setenv("OPENCV_IO_ENABLE_OPENEXR", "1", 0) == 0;
    (void)exr_enabled;
    if (is_npy(path)) return parse_npy(read_bytes(path), path, depth_scale);

    const cv::Mat image = imread_or_fail(path, "16-bit PNG in millimetres, float TIFF/EXR in metres, or .npy");
    if (image.channels() != 1) {
        fail(path, "depth has " + std::to_string(image.channels()) +
                       " channels, expected 1 (16-bit PNG in millimetres, float TIFF/EXR in metres, or .npy)");
    }
    DepthImage out;
    switch (image.depth()) {
        case CV_16U:
            out.data = io_detail::integer_depth_to_metres(image, depth_scale);
            break;
        case CV_32F:
        case CV_64F:
            io_detail::require_no_depth_scale(depth_scale, path);
            out.data = image.isContinuous() ? image : image.clone();
            break;
        default:
            fail(path,
                 depth_name(image.depth()) +
                     " image cannot be depth (use a 16-bit PNG in millimetres, float TIFF/EXR in metres, or .npy)");
    }
    return out;
}

RgbImage read_rgb(const std::string& path, long long max_pixels) {
    check_declared_size(path, max_pixels, rgb_work_bytes_per_pixel);
    if (is_npy(path)) return parse_npy_rgb(read_bytes(path), path);
    const cv::Mat image = imread_or_fail(path, "an 8-bit PNG or JPEG");
    if (image.depth() != CV_8U) fail(path, depth_name(image.depth()) + " image, rgb must be 8 bits a channel");
    RgbImage out;
    switch (image.channels()) {
        case 1:
            cv::cvtColor(image, out.data, cv::COLOR_GRAY2RGB);
            break;
        case 3:
            cv::cvtColor(image, out.data, cv::COLOR_BGR2RGB);
            break;
        case 4:
            cv::cvtColor(image, out.data, cv::COLOR_BGRA2RGB);
            break;
        default:
            fail(path, std::to_string(image.channels()) + " channels, rgb must have 1, 3 or 4");
    }
    return out;
}

namespace {

// ---- camera forms ----------------------------------------------------------------------------

[[noreturn]] void camera_error(const std::string& what) {
    throw std::invalid_argument("camera: " + what);
}

void allow_only(const json& j, std::initializer_list<const char*> keys, const char* form) {
    for (const auto& item : j.items()) {
        if (std::none_of(keys.begin(), keys.end(), [&](const char* k) { return item.key() == k; })) {
            camera_error("unknown key '" + item.key() + "' in " + form);
        }
    }
}

double camera_number(const json& j, const char* key) {
    if (!j.contains(key)) camera_error(std::string(key) + " is missing");
    return number_field(j.at(key), "camera", key);
}

// width and height together, or neither (0: not known).
void camera_size(const json& j, const char* width_key, const char* height_key, Camera& cam) {
    if (!j.contains(width_key) && !j.contains(height_key)) return;
    for (const char* key : {width_key, height_key}) {
        if (!j.contains(key))
            camera_error(std::string(key) + " is missing (give both " + width_key + " and " + height_key +
                         ", or neither)");
    }
    cam.width = integer_field(j.at(width_key), "camera", width_key);
    cam.height = integer_field(j.at(height_key), "camera", height_key);
    if (cam.width <= 0 || cam.height <= 0) {
        camera_error(std::string(width_key) + " and " + height_key + " must be positive, got " +
                     std::to_string(cam.width) + " x " + std::to_string(cam.height));
    }
}

// A 3x3 matrix given as 9 numbers (row by row, or column by column for Open3D's JSON) or as
// three rows of three.
Eigen::Matrix3d matrix3(const json& j, const std::string& key, bool flat_is_column_major) {
    const std::string expected = key + " must be 3x3 (9 numbers or 3 rows of 3)";
    if (!j.is_array()) camera_error(expected + ", got " + short_dump(j));
    Eigen::Matrix3d m;
    if (j.size() == 3 && j[0].is_array()) {
        for (int r = 0; r < 3; ++r) {
            const json& row = j[static_cast<std::size_t>(r)];
            if (!row.is_array() || row.size() != 3) camera_error(expected + ", got " + short_dump(j));
            for (int c = 0; c < 3; ++c) m(r, c) = number_field(row[static_cast<std::size_t>(c)], "camera", key);
        }
        return m;
    }
    if (j.size() != 9) camera_error(expected + ", got " + std::to_string(j.size()) + " numbers");
    for (int k = 0; k < 9; ++k) {
        const double v = number_field(j[static_cast<std::size_t>(k)], "camera", key);
        if (flat_is_column_major) {
            m(k % 3, k / 3) = v;
        } else {
            m(k / 3, k % 3) = v;
        }
    }
    return m;
}

// fx, fy, cx, cy from an intrinsic matrix [[fx, 0, cx], [0, fy, cy], [0, 0, 1]].
Camera camera_of_matrix(const Eigen::Matrix3d& k, const std::string& key) {
    const auto at = [&](int r, int c) { return key + "[" + std::to_string(r) + "][" + std::to_string(c) + "]"; };
    for (const auto& [r, c, want] :
         {std::tuple{1, 0, 0.0}, std::tuple{2, 0, 0.0}, std::tuple{2, 1, 0.0}, std::tuple{2, 2, 1.0}}) {
        if (k(r, c) != want) {
            camera_error(at(r, c) + " must be " + (want == 0.0 ? "0" : "1") + " in a pinhole matrix, got " +
                         std::to_string(k(r, c)));
        }
    }
    if (k(0, 1) != 0.0) {
        camera_error(at(0, 1) + " (skew) is " + std::to_string(k(0, 1)) + "; graspfind's pinhole camera has none");
    }
    Camera cam{k(0, 0), k(1, 1), k(0, 2), k(1, 2)};
    if (!(std::isfinite(cam.fx) && cam.fx > 0.0)) camera_error(at(0, 0) + " (fx) must be positive and finite");
    if (!(std::isfinite(cam.fy) && cam.fy > 0.0)) camera_error(at(1, 1) + " (fy) must be positive and finite");
    return cam;
}

// Distortion coefficients must all be 0: the core's camera is a pinhole.
void require_no_distortion(const json& j, const char* key, const std::string& model) {
    if (!j.contains(key) || j.at(key).is_null()) return;
    const json& d = j.at(key);
    if (!d.is_array()) camera_error(std::string(key) + " must be a list of distortion coefficients");
    for (const json& c : d) {
        if (number_field(c, "camera", key) != 0.0) {
            camera_error(std::string(key) + " (distortion" + (model.empty() ? "" : " model " + model) +
                         ") is not zero; graspfind takes undistorted images: undistort or rectify them first "
                         "(e.g. cv2.undistort) and give the camera of the result (for ROS, P's 3x3 part as K)");
        }
    }
}

std::string model_name(const json& j, const char* key) {
    if (!j.contains(key) || j.at(key).is_null()) return "";
    return j.at(key).is_string() ? j.at(key).get<std::string>() : j.at(key).dump();
}

Camera camera_from_camera_info(const json& j) {
    allow_only(j,
               {"header", "height", "width", "distortion_model", "D", "d", "K", "k", "R", "r", "P", "p", "binning_x",
                "binning_y", "roi"},
               "a sensor_msgs/CameraInfo");
    const char* key = j.contains("K") ? "K" : "k";
    if (!j.contains(key)) camera_error("K is missing (sensor_msgs/CameraInfo's K, or k in ROS 2)");
    Camera cam = camera_of_matrix(matrix3(j.at(key), key, false), key);
    require_no_distortion(j, j.contains("D") ? "D" : "d", model_name(j, "distortion_model"));
    camera_size(j, "width", "height", cam);
    return cam;
}

Camera camera_from_open3d(const json& j) {
    allow_only(j, {"intrinsic_matrix", "width", "height"}, "an Open3D PinholeCameraIntrinsic");
    if (!j.contains("intrinsic_matrix")) camera_error("intrinsic_matrix is missing (Open3D's JSON)");
    // Open3D writes the matrix as 9 numbers column by column (Eigen's order).
    Camera cam = camera_of_matrix(matrix3(j.at("intrinsic_matrix"), "intrinsic_matrix", true), "intrinsic_matrix");
    camera_size(j, "width", "height", cam);
    return cam;
}

Camera camera_from_realsense(const json& j) {
    allow_only(j, {"fx", "fy", "ppx", "ppy", "width", "height", "model", "coeffs"}, "RealSense intrinsics");
    Camera cam{camera_number(j, "fx"), camera_number(j, "fy"), camera_number(j, "ppx"), camera_number(j, "ppy")};
    require_no_distortion(j, "coeffs", model_name(j, "model"));
    camera_size(j, "width", "height", cam);
    return cam;
}

Camera camera_from_pinhole(const json& j) {
    allow_only(j, {"fx", "fy", "cx", "cy", "width", "height"},
               "a camera (expected fx, fy, cx, cy [, width, height]; or K as in ROS's CameraInfo, "
               "intrinsic_matrix as in Open3D, or ppx, ppy as in RealSense)");
    Camera cam{camera_number(j, "fx"), camera_number(j, "fy"), camera_number(j, "cx"), camera_number(j, "cy")};
    camera_size(j, "width", "height", cam);
    return cam;
}

}  // namespace

Camera camera_from_json(const json& j, CameraForm form) {
    if (!j.is_object()) camera_error("expected an object, got " + short_dump(j));
    if (form == CameraForm::any) {
        form = j.contains("K") || j.contains("k")       ? CameraForm::camera_info
               : j.contains("intrinsic_matrix")         ? CameraForm::open3d
               : j.contains("ppx") || j.contains("ppy") ? CameraForm::realsense
                                                        : CameraForm::pinhole;
    }
    Camera cam;
    switch (form) {
        case CameraForm::camera_info:
            cam = camera_from_camera_info(j);
            break;
        case CameraForm::open3d:
            cam = camera_from_open3d(j);
            break;
        case CameraForm::realsense:
            cam = camera_from_realsense(j);
            break;
        default:
            cam = camera_from_pinhole(j);
    }
    validate(cam);
    return cam;
}

json to_json(const Camera& camera) {
    json j{{"fx", camera.fx}, {"fy", camera.fy}, {"cx", camera.cx}, {"cy", camera.cy}};
    if (camera.width > 0) {
        j["width"] = camera.width;
        j["height"] = camera.height;
    }
    return j;
}

Config config_from_json(const json& j, const Config& base) {
    if (!j.is_object()) throw std::invalid_argument("config: expected an object, got " + short_dump(j));
    Config c = base;
    for (const auto& item : j.items()) {
        const std::string& key = item.key();
        const json& value = item.value();
        const auto d =
            std::find_if(double_fields().begin(), double_fields().end(), [&](const auto& f) { return key == f.first; });
        if (d != double_fields().end()) {
            c.*(d->second) = number_field(value, "config", key);
            continue;
        }
        const auto i =
            std::find_if(int_fields().begin(), int_fields().end(), [&](const auto& f) { return key == f.first; });
        if (i != int_fields().end()) {
            c.*(i->second) = integer_field(value, "config", key);
            continue;
        }
        if (key == "require_clearance") {
            if (!value.is_boolean()) {
                throw std::invalid_argument("config: require_clearance must be true or false, got " +
                                            short_dump(value));
            }
            c.require_clearance = value.get<bool>();
            continue;
        }
        if (key == "object_test") {
            const auto t = std::find_if(object_tests().begin(), object_tests().end(), [&](const auto& f) {
                return value.is_string() && value.get<std::string>() == f.first;
            });
            if (t == object_tests().end()) {
                throw std::invalid_argument("config: object_test must be \"color\" or \"foreground\", got " +
                                            short_dump(value));
            }
            c.object_test = t->second;
            continue;
        }
        if (key == "object_hues") {
            const std::string what = "config: object_hues must be a list of [lo_deg, hi_deg] pairs, got ";
            if (!value.is_array()) throw std::invalid_argument(what + short_dump(value));
            c.object_hues.clear();
            for (const json& pair : value) {
                if (!pair.is_array() || pair.size() != 2 || !pair[0].is_number() || !pair[1].is_number()) {
                    throw std::invalid_argument(what + short_dump(pair));
                }
                c.object_hues.push_back({pair[0].get<double>(), pair[1].get<double>()});
            }
            continue;
        }
        throw std::invalid_argument("config: unknown key '" + key + "'");
    }
    validate(c);
    return c;
}

json to_json(const Config& config) {
    json j = json::object();
    for (const auto& [key, member] : double_fields()) j[key] = config.*member;
    for (const auto& [key, member] : int_fields()) j[key] = config.*member;
    j["require_clearance"] = config.require_clearance;
    for (const auto& [key, value] : object_tests()) {
        if (value == config.object_test) j["object_test"] = key;
    }
    json hues = json::array();
    for (const HueRange& h : config.object_hues) hues.push_back({h.lo_deg, h.hi_deg});
    j["object_hues"] = hues;
    return j;
}

Camera read_camera(const std::string& path) {
    const json j = parse_json_file(path);
    try {
        return camera_from_json(j);
    } catch (const std::invalid_argument& e) {
        fail(path, e.what());
    }
}

Config read_config(const std::string& path) {
    const json j = parse_json_file(path);
    try {
        return config_from_json(j);
    } catch (const std::invalid_argument& e) {
        fail(path, e.what());
    }
}

namespace {

json matrix_rows(const Eigen::Matrix4d& m) {
    json rows = json::array();
    for (int r = 0; r < 4; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
    return rows;
}

// pose (4x4, row by row), position [x, y, z] and quaternion [x, y, z, w] under the given names.
void put_pose(json& j, const Eigen::Matrix4d& pose, const char* pose_key, const char* position_key,
              const char* quaternion_key) {
    j[pose_key] = matrix_rows(pose);
    j[position_key] = {pose(0, 3), pose(1, 3), pose(2, 3)};
    const Eigen::Vector4d q = quaternion_xyzw(pose.topLeftCorner<3, 3>());
    j[quaternion_key] = {q[0], q[1], q[2], q[3]};
}

std::array<double, 4> numbers(const json& j, std::size_t n, const std::string& name, const char* key) {
    if (!j.is_array() || j.size() != n) {
        throw std::invalid_argument(name + ": " + key + " must be a list of " + std::to_string(n) + " numbers, got " +
                                    short_dump(j));
    }
    std::array<double, 4> out{};
    for (std::size_t k = 0; k < n; ++k) out[k] = number_field(j[k], name, key);
    return out;
}

}  // namespace

json to_json(const Grasp& g) {
    json j = {{"center", {g.center.x(), g.center.y()}},
              {"angle", g.angle},
              {"width_px", g.width_px},
              {"p1", {g.p1.x(), g.p1.y()}},
              {"p2", {g.p2.x(), g.p2.y()}},
              {"score", g.score},
              {"quality", g.quality},
              {"support", g.support},
              {"object_id", g.object_id},
              {"depth", g.depth}};
    if (g.width_m) j["width_m"] = *g.width_m;
    if (g.pose) put_pose(j, *g.pose, "pose", "position", "quaternion");
    if (g.pose_world) put_pose(j, *g.pose_world, "pose_world", "position_world", "quaternion_world");
    return j;
}

json to_json(const std::vector<Grasp>& grasps) {
    json j = json::array();
    for (const Grasp& g : grasps) j.push_back(to_json(g));
    return j;
}

json grasps_document(const std::vector<Grasp>& grasps, int rows, int cols, const std::optional<Camera>& camera,
                     const std::optional<Eigen::Matrix4d>& camera_pose, const json& source) {
    return json{{"schema", kGraspsSchema},
                {"schema_version", kGraspsSchemaVersion},
                {"rows", rows},
                {"cols", cols},
                {"camera", camera ? to_json(*camera) : json(nullptr)},
                {"camera_pose", camera_pose ? matrix_rows(*camera_pose) : json(nullptr)},
                {"source", source},
                {"grasps", to_json(grasps)}};
}

Eigen::Matrix4d pose_from_json(const json& j, const std::string& name) {
    Eigen::Matrix4d pose;
    if (j.is_array()) {
        if (j.size() != 4) throw std::invalid_argument(name + ": a 4x4 pose needs 4 rows, got " + short_dump(j));
        for (int r = 0; r < 4; ++r) {
            const auto row = numbers(j[static_cast<std::size_t>(r)], 4, name, "each row");
            for (int c = 0; c < 4; ++c) pose(r, c) = row[static_cast<std::size_t>(c)];
        }
    } else if (j.is_object() && j.contains("position") && j.contains("quaternion") && j.size() == 2) {
        const auto p = numbers(j.at("position"), 3, name, "position");
        const auto q = numbers(j.at("quaternion"), 4, name, "quaternion");
        pose = pose_from_position_quaternion({p[0], p[1], p[2]}, {q[0], q[1], q[2], q[3]}, name);
    } else {
        throw std::invalid_argument(name +
                                    ": expected a 4x4 matrix (4 rows of 4) or {\"position\": [x, y, z], "
                                    "\"quaternion\": [x, y, z, w]}, got " +
                                    short_dump(j));
    }
    check_rigid(pose, name);
    return pose;
}

Eigen::Matrix4d read_pose(const std::string& text_or_path, const std::string& name) {
    const std::size_t first = text_or_path.find_first_not_of(" \t\n");
    const bool inline_json = first != std::string::npos && (text_or_path[first] == '[' || text_or_path[first] == '{');
    json j;
    if (inline_json) {
        try {
            j = json::parse(text_or_path);
        } catch (const nlohmann::json::parse_error& e) {
            fail(name, std::string("not valid JSON (") + e.what() + ")");
        }
    } else {
        j = parse_json_file(text_or_path);
    }
    return pose_from_json(j, name);
}

cv::Mat depth_picture(const DepthImage& depth) {
    const DepthView v = depth.view();
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (int r = 0; r < v.rows; ++r) {
        for (int c = 0; c < v.cols; ++c) {
            const double z = v.at(r, c);
            if (std::isfinite(z) && z > 0.0) {
                lo = std::min(lo, z);
                hi = std::max(hi, z);
            }
        }
    }
    cv::Mat grey(v.rows, v.cols, CV_8UC1, cv::Scalar(0));
    for (int r = 0; r < v.rows; ++r) {
        auto* row = grey.ptr<std::uint8_t>(r);
        for (int c = 0; c < v.cols; ++c) {
            const double z = v.at(r, c);
            if (!(std::isfinite(z) && z > 0.0)) continue;
            const double t = hi > lo ? (z - lo) / (hi - lo) : 0.0;  // 0 near, 1 far
            row[c] = static_cast<std::uint8_t>(std::lround(230.0 - 170.0 * t));
        }
    }
    cv::Mat rgb;
    cv::cvtColor(grey, rgb, cv::COLOR_GRAY2RGB);
    return rgb;
}

cv::Mat draw_grasps(const cv::Mat& image, const std::vector<Candidate>& grasps, bool numbered) {
    cv::Mat out;
    if (image.type() == CV_8UC3) {
        out = image.clone();
    } else if (image.type() == CV_8UC1) {
        cv::cvtColor(image, out, cv::COLOR_GRAY2RGB);
    } else {
        throw std::invalid_argument("image: draw_grasps takes 8-bit RGB or grey");
    }
    // Every mark is drawn twice: a white halo two pixels wider, then the colour. Whatever the
    // object's colour, the red or the white differs from it by at least half the range in some
    // channel (where red's green and blue are low, white's are high), so no jaw vanishes.
    const cv::Scalar red(255, 0, 0), green(0, 200, 0), white(255, 255, 255), black(0, 0, 0);  // RGB order
    const auto line = [&](cv::Point2d a, cv::Point2d b, const cv::Scalar& colour, int thickness) {
        cv::line(out, fixed(a), fixed(b), white, thickness + 2, cv::LINE_8, shift);
        cv::line(out, fixed(a), fixed(b), colour, thickness, cv::LINE_8, shift);
    };
    for (const Candidate& g : grasps) {
        const cv::Point2d d = closing_direction(g);
        const cv::Point2d n(-d.y, d.x);
        const double half = std::max(3.5, 0.2 * g.width_px);
        const cv::Point2d p1(g.p1.x(), g.p1.y()), p2(g.p2.x(), g.p2.y());
        line(p1, p2, red, 1);
        for (const cv::Point2d& p : {p1, p2}) line(p - half * n, p + half * n, red, 2);
    }
    for (const Candidate& g : grasps) {  // dots last, so no jaw covers a centre
        const cv::Point centre = fixed({g.center.x(), g.center.y()});
        cv::circle(out, centre, 3 << shift, white, cv::FILLED, cv::LINE_8, shift);
        cv::circle(out, centre, 2 << shift, green, cv::FILLED, cv::LINE_8, shift);
    }
    if (numbered) {  // the rank, 1 for the best, just outside the first jaw (grasps of one centre differ there)
        for (std::size_t i = 0; i < grasps.size(); ++i) {
            const Candidate& g = grasps[i];
            const std::string rank = std::to_string(i + 1);
            int baseline = 0;
            const cv::Size size = cv::getTextSize(rank, cv::FONT_HERSHEY_SIMPLEX, 0.4, 1, &baseline);
            const cv::Point2d at = cv::Point2d(g.p1.x(), g.p1.y()) - 9.0 * closing_direction(g);
            const cv::Point corner(static_cast<int>(std::lround(at.x - size.width / 2.0)),
                                   static_cast<int>(std::lround(at.y + size.height / 2.0)));
            cv::putText(out, rank, corner, cv::FONT_HERSHEY_SIMPLEX, 0.4, black, 3, cv::LINE_AA);
            cv::putText(out, rank, corner, cv::FONT_HERSHEY_SIMPLEX, 0.4, white, 1, cv::LINE_AA);
        }
    }
    return out;
}

cv::Mat draw_grasps(const cv::Mat& image, const std::vector<Grasp>& grasps, bool numbered) {
    return draw_grasps(image, std::vector<Candidate>(grasps.begin(), grasps.end()), numbered);
}

cv::Mat text_panel(const std::vector<std::string>& lines, int width) {
    if (width < 64 || width > 16384) {
        throw std::invalid_argument("width: must be in [64, 16384] pixels, got " + std::to_string(width));
    }
    constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX, kMargin = 6, kLeading = 6;
    constexpr double kScale = 0.45;
    int baseline = 0;
    const int line_height = cv::getTextSize("Ag", kFont, kScale, 1, &baseline).height + baseline + kLeading;
    const auto fits = [&](const std::string& text) {
        return cv::getTextSize(text, kFont, kScale, 1, &baseline).width <= width - 2 * kMargin;
    };
    // Word wrap: a word too long for a row of its own is cut where it stops fitting.
    std::vector<std::string> rows;
    for (const std::string& line : lines) {
        std::istringstream words(line);
        std::string row, word;
        while (words >> word) {
            const std::string longer = row.empty() ? word : row + " " + word;
            if (fits(longer)) {
                row = longer;
                continue;
            }
            if (!row.empty()) rows.push_back(row);
            row = word;
            while (!fits(row) && row.size() > 1) {
                std::size_t n = row.size() - 1;
                while (n > 1 && !fits(row.substr(0, n))) --n;
                rows.push_back(row.substr(0, n));
                row = row.substr(n);
            }
        }
        rows.push_back(row);  // an empty line keeps its row
    }
    if (rows.empty()) rows.emplace_back();
    cv::Mat out(static_cast<int>(rows.size()) * line_height + 2 * kMargin, width, CV_8UC3, cv::Scalar(255, 255, 255));
    for (std::size_t i = 0; i < rows.size(); ++i) {
        const int y = kMargin + (static_cast<int>(i) + 1) * line_height - baseline - kLeading / 2;
        cv::putText(out, rows[i], {kMargin, y}, kFont, kScale, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    }
    return out;
}

void write_png(const std::string& path, const cv::Mat& rgb) {
    cv::Mat bgr;
    if (rgb.type() == CV_8UC3) {
        cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
    } else if (rgb.type() == CV_8UC1) {
        bgr = rgb;
    } else {
        fail(path, "write_png takes 8-bit RGB or grey");
    }
    bool ok = false;
    try {
        ok = cv::imwrite(path, bgr);
    } catch (const cv::Exception& e) {
        fail(path, std::string("cannot write the image (") + e.err + ")");
    }
    if (!ok) fail(path, "cannot write the image");
}

void write_text(const std::string& path, const std::string& text) {
    std::ofstream out(path, std::ios::binary);
    if (!out) fail(path, "cannot be opened for writing");
    out << text;
    out.close();
    if (!out) fail(path, "cannot write");
}

void write_stderr_line(const std::string& line) {
    const std::lock_guard<std::mutex> lock(quiet_mutex);
    std::fflush(stderr);
    const std::string text = line + "\n";
    const int fd = quiet_depth > 0 && quiet_saved >= 0 ? quiet_saved : STDERR_FILENO;
    for (std::size_t done = 0; done < text.size();) {
        const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
        if (n <= 0) return;  // stderr gone: nothing else to tell
        done += static_cast<std::size_t>(n);
    }
}

}  // namespace graspfind
