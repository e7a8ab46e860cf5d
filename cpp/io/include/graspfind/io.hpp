// File input and output for graspfind (the CLI, the bindings, the bench): depth and RGB images
// from disk, the camera and the configuration as JSON, the grasps as JSON, and the grasps drawn
// over an image.
//
// Every function that reads a file throws std::invalid_argument with a message that starts with
// the path and says what is wrong ("depth.npy: unsupported dtype '<i8' ..."), so the CLI can print
// it as its one line of error.
#pragma once

#include "graspfind/types.hpp"

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace graspfind {

// JSON that keeps the order of its keys, so the output reads in the documented order.
using Json = nlohmann::ordered_json;

// A depth image in metres that owns its pixels: CV_32FC1 or CV_64FC1, continuous, C order.
struct DepthImage {
    cv::Mat data;
    DepthView view() const;
    int rows() const { return data.rows; }
    int cols() const { return data.cols; }
};

// An RGB image that owns its pixels: CV_8UC3, continuous, channels in R, G, B order.
struct RgbImage {
    cv::Mat data;
    RgbView view() const;
    int rows() const { return data.rows; }
    int cols() const { return data.cols; }
};

// Depth from a file, chosen by content (a .npy by its magic or its extension, else OpenCV):
//   16-bit PNG (or TIFF)   integer units of depth_scale metres (default 0.001: millimetres),
//                          converted to float32 metres by graspfind::depth_to_metres; 0 stays 0
//   float32/64 TIFF, EXR   metres, kept as they are (EXR: sets OPENCV_IO_ENABLE_OPENEXR=1 if unset)
//   .npy                   float32 or float64 metres, or uint16 units as a 16-bit PNG; 2-D, C or
//                          Fortran order
// 8-bit, multi-channel and other images are rejected, never reinterpreted as metres. A
// depth_scale given for float depth is an error (it is metres already), as is one that is not
// positive and finite ("depth_scale: ...").
//
// Before anything is decoded, the file's header is read (read_image_header) and checked against
// the pixel budget max_pixels and the decompression-bomb rule (check_image_budget).
// One line on stderr, safe beside decodes on other threads (which mute stderr while libpng talks).
void write_stderr_line(const std::string& line);

DepthImage read_depth(const std::string& path, std::optional<double> depth_scale = std::nullopt,
                      long long max_pixels = Config{}.max_pixels);

// A NumPy .npy file's header (format versions 1.0, 2.0 and 3.0): the dtype as NumPy spells it
// ('<f4', '|u1'), the order, the shape, and where the data starts in the file. `bytes` need hold
// only the file's beginning, up to the end of the header. Errors start with `name`.
struct NpyHeader {
    std::string descr;
    bool fortran_order = false;
    std::vector<std::uint64_t> shape;
    std::size_t data_offset = 0;  //!< bytes from the start of the file to the data
};
NpyHeader parse_npy_header(const std::string& bytes, const std::string& name);

// A NumPy .npy file's bytes as depth (little-endian '<f4', '<f8' or '<u2', 2-D, C or Fortran
// order, nothing after the data), depth_scale as for read_depth. `name` starts every error message.
DepthImage parse_npy(const std::string& bytes, const std::string& name,
                     std::optional<double> depth_scale = std::nullopt);

// A NumPy .npy file's bytes as RGB: uint8 ('|u1'), shape (H, W, 3), C or Fortran order, nothing
// after the data. `name` starts every error message.
RgbImage parse_npy_rgb(const std::string& bytes, const std::string& name);

// RGB from a PNG or JPEG (anything cv::imread reads at 8 bits a channel): grey and BGRA are
// converted to RGB, 16-bit images are rejected. A .npy (by its magic or its extension) is read
// with parse_npy_rgb. The header is checked first, as for read_depth.
RgbImage read_rgb(const std::string& path, long long max_pixels = Config{}.max_pixels);

// The camera from JSON in any of the forms users have (errors start with "camera: " and name the
// field; the result is validated):
//   pinhole      {"fx", "fy", "cx", "cy"} pixels, optionally "width" and "height"
//   camera_info  ROS sensor_msgs/CameraInfo as a dict: "K" (ROS 1) or "k" (ROS 2), 9 numbers row
//                by row (or 3 rows), "width", "height"; "D"/"d" must be all 0 (undistort first)
//   open3d       Open3D's PinholeCameraIntrinsic JSON: "intrinsic_matrix", 9 numbers column by
//                column (or 3 rows), "width", "height"
//   realsense    pyrealsense2 intrinsics: "fx", "fy", "ppx", "ppy", "width", "height", "model",
//                "coeffs" (must be all 0: undistort first)
// CameraForm::any picks the form by its keys (K/k, intrinsic_matrix, ppx/ppy, else pinhole).
// A matrix must be a pinhole's: [[fx, 0, cx], [0, fy, cy], [0, 0, 1]].
enum class CameraForm { any, pinhole, camera_info, open3d, realsense };
Camera camera_from_json(const Json& json, CameraForm form = CameraForm::any);
Json to_json(const Camera& camera);

// Every field of Config under its C++ name; object_test as "color" or "foreground";
// object_hues as [[lo_deg, hi_deg], ...]. Keys not given keep the values of `base`; an unknown key
// is an error naming it. The result is validated. Errors start with "config: ".
Config config_from_json(const Json& json, const Config& base = Config{});
Json to_json(const Config& config);

// Read and parse a JSON file; errors start with the path.
Camera read_camera(const std::string& path);
Config read_config(const std::string& path);

// The grasps' JSON schema, version 1 (README "Grasps as JSON"). One object per grasp: center
// [u, v], angle, width_px, p1 [u, v], p2 [u, v], score, quality, support, object_id, depth; with
// a camera also width_m, pose (4x4, camera frame, row by row), position [x, y, z] and quaternion
// [x, y, z, w]; with the camera's pose also pose_world, position_world and quaternion_world.
Json to_json(const Grasp& grasp);
Json to_json(const std::vector<Grasp>& grasps);

// The document the CLI and the demo write: {"schema": "graspfind.grasps", "schema_version": 1,
// "rows", "cols", "camera" (or null), "camera_pose" (camera to world, 4x4, or null), "source"
// (what the caller says the grasps came from: files, a scene), "grasps": [...]}.
inline constexpr const char* kGraspsSchema = "graspfind.grasps";
inline constexpr int kGraspsSchemaVersion = 1;
Json grasps_document(const std::vector<Grasp>& grasps, int rows, int cols, const std::optional<Camera>& camera,
                     const std::optional<Eigen::Matrix4d>& camera_pose, const Json& source);

// A rigid pose from JSON: a 4x4 matrix (4 rows of 4) or {"position": [x, y, z], "quaternion":
// [x, y, z, w]}; checked with check_rigid. Errors start with `name`.
Eigen::Matrix4d pose_from_json(const Json& json, const std::string& name);
// The same from inline JSON text (starting with '[' or '{') or from a file of it.
Eigen::Matrix4d read_pose(const std::string& text_or_path, const std::string& name);

// A grey picture of the depth (CV_8UC3, RGB): near is bright, far is dark, no reading is black.
cv::Mat depth_picture(const DepthImage& depth);

// The grasps drawn over a copy of `image` (CV_8UC3 in RGB order, or CV_8UC1 grey), as in the
// report's figures: each jaw a red segment through its contact, perpendicular to the closing
// direction and 0.4 x width long (at least 7 px), a thin red line between the contacts, and the
// centre a green dot; every mark over a white halo one pixel wide, so it shows on objects of any
// colour (red on red included). With `numbered`, each grasp's rank (1 for the first) just outside
// its first contact, white on black. The one overlay: the CLI's --overlay and graspfind.draw both use it.
// Returns CV_8UC3, RGB.
cv::Mat draw_grasps(const cv::Mat& image, const std::vector<Candidate>& grasps, bool numbered = true);
cv::Mat draw_grasps(const cv::Mat& image, const std::vector<Grasp>& grasps, bool numbered = true);

// Lines of text, black on white, in a picture `width` pixels wide (CV_8UC3, RGB): each line
// wrapped at word boundaries to the width, as many rows as the text needs (at least one). For
// pictures that carry their explanation, such as the demo's stages.png. Throws
// std::invalid_argument naming `width` unless it is in [64, 16384].
cv::Mat text_panel(const std::vector<std::string>& lines, int width);

// Writes an RGB (or grey) 8-bit image, as PNG for a .png path (OpenCV picks the format by the
// extension); throws "PATH: cannot write the image" on failure.
void write_png(const std::string& path, const cv::Mat& rgb);

// Writes text to a file; throws "PATH: cannot write" on failure.
void write_text(const std::string& path, const std::string& text);

}  // namespace graspfind
