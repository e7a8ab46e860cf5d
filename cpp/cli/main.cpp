// graspfind_cli: reads one depth image (and optionally its RGB image), finds the n best
// parallel-jaw grasps and prints them as JSON; can also draw them over the image.
//
// Exit status: 0 on success, 2 on any bad input or argument (one line on stderr naming the file
// or option and the problem: a file over the pixel budget is bad input), 3 when memory runs out,
// 1 on an unexpected internal error; each failure prints one line.
#include "graspfind/io.hpp"

#include "graspfind/pipeline.hpp"

#include <CLI/CLI.hpp>
#include <opencv2/core/utils/logger.hpp>

#include <algorithm>
#include <exception>
#include <new>
#include <iostream>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

using graspfind::Camera;
using graspfind::Config;
using json = graspfind::Json;

std::string one_line(std::string text) {
    std::replace(text.begin(), text.end(), '\n', ' ');
    return text;
}

std::string shape(int rows, int cols) {
    return "(" + std::to_string(rows) + ", " + std::to_string(cols) + ")";
}

struct Arguments {
    std::string depth_path;
    std::string rgb_path;
    std::optional<double> depth_scale;
    std::optional<int> max_pixels;
    double fx = 0.0, fy = 0.0, cx = 0.0, cy = 0.0;
    std::string camera_path;
    std::string camera_pose;
    std::string config_path;
    int n_best = 6;
    std::string json_path;
    std::string overlay_path;
};

int run(const Arguments& args, const CLI::App& app) {
    Config config = args.config_path.empty() ? Config{} : graspfind::read_config(args.config_path);
    if (args.max_pixels) {
        if (*args.max_pixels < 1)
            throw std::invalid_argument("--max-pixels: must be at least 1, got " + std::to_string(*args.max_pixels));
        config.max_pixels = *args.max_pixels;
    }
    const graspfind::DepthImage depth = graspfind::read_depth(args.depth_path, args.depth_scale, config.max_pixels);

    graspfind::RgbImage rgb;
    if (!args.rgb_path.empty()) {
        rgb = graspfind::read_rgb(args.rgb_path, config.max_pixels);
        if (rgb.rows() != depth.rows() || rgb.cols() != depth.cols()) {
            throw std::invalid_argument(args.rgb_path + ": rgb shape " + shape(rgb.rows(), rgb.cols()) +
                                        " does not match depth " + args.depth_path + " " +
                                        shape(depth.rows(), depth.cols()));
        }
    }

    std::optional<Camera> camera;
    const char* flags[] = {"--fx", "--fy", "--cx", "--cy"};
    std::string given, missing;
    for (const char* f : flags) (app.count(f) > 0 ? given : missing) += std::string(f) + " ";
    if (!args.camera_path.empty()) {
        camera = graspfind::read_camera(args.camera_path);
    } else if (!given.empty() && !missing.empty()) {
        throw std::invalid_argument("camera: give all of --fx, --fy, --cx, --cy or none; missing " +
                                    missing.substr(0, missing.size() - 1));
    } else if (!given.empty()) {
        camera = Camera{args.fx, args.fy, args.cx, args.cy};
        graspfind::validate(*camera);
    }

    if (args.n_best < 1)
        throw std::invalid_argument("--n-best: must be at least 1, got " + std::to_string(args.n_best));

    std::optional<Eigen::Matrix4d> camera_pose;
    if (!args.camera_pose.empty()) {
        if (!camera) throw std::invalid_argument("--camera-pose: needs a camera (--camera or --fx --fy --cx --cy)");
        camera_pose = graspfind::read_pose(args.camera_pose, "--camera-pose");
    }

    std::vector<graspfind::Grasp> grasps = graspfind::find_grasp(depth.view(), rgb.view(), camera, config, args.n_best);
    if (camera_pose) graspfind::attach_world_poses(grasps, *camera_pose);

    const json source = {{"depth", args.depth_path},
                         {"rgb", args.rgb_path.empty() ? json(nullptr) : json(args.rgb_path)},
                         {"n_best", args.n_best}};
    const std::string text =
        graspfind::grasps_document(grasps, depth.rows(), depth.cols(), camera, camera_pose, source).dump(2) + "\n";

    if (!args.overlay_path.empty()) {
        const cv::Mat background = rgb.data.empty() ? graspfind::depth_picture(depth) : rgb.data;
        graspfind::write_png(args.overlay_path, graspfind::draw_grasps(background, grasps));
    }
    if (args.json_path.empty()) {
        std::cout << text;
    } else {
        graspfind::write_text(args.json_path, text);
        std::cout << grasps.size() << " grasps written to " << args.json_path << "\n";
    }
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);  // errors are ours to report

    CLI::App app{
        "Find parallel-jaw grasps in one depth image (and its RGB image), analytically.\n"
        "Depth: 16-bit PNG in millimetres (or --depth-scale metres a unit), float32 TIFF/EXR in metres, or .npy\n"
        "(float32/float64 metres, uint16 as a 16-bit PNG). RGB: 8-bit PNG or JPEG of the same size, or a uint8\n"
        "(H, W, 3) .npy. Prints the grasps as JSON.",
        "graspfind_cli"};
    Arguments args;
    app.add_option("depth", args.depth_path, "depth image")->required();
    app.add_option("rgb", args.rgb_path, "RGB image of the same size (enables the colour object test)");
    auto* fx = app.add_option("--fx", args.fx, "focal length in x, pixels (give all of --fx --fy --cx --cy)");
    auto* fy = app.add_option("--fy", args.fy, "focal length in y, pixels");
    auto* cx = app.add_option("--cx", args.cx, "principal point x, pixels");
    auto* cy = app.add_option("--cy", args.cy, "principal point y, pixels");
    auto* cam = app.add_option("--camera", args.camera_path,
                               "camera intrinsics JSON: {\"fx\",\"fy\",\"cx\",\"cy\"}, a ROS CameraInfo (K, width, "
                               "height), Open3D's intrinsic JSON or RealSense intrinsics (fx, fy, ppx, ppy)");
    for (auto* o : {fx, fy, cx, cy}) cam->excludes(o);
    app.add_option("--camera-pose", args.camera_pose,
                   "the camera's pose in the world (camera to world), inline JSON or a file: a 4x4 matrix "
                   "[[...], ...] or {\"position\": [x, y, z], \"quaternion\": [x, y, z, w]}; adds world poses");
    app.add_option("--depth-scale", args.depth_scale,
                   "metres per unit of 16-bit depth (PNG, uint16 .npy); default 0.001 (millimetres), 0.0001 for the "
                   "RealSense D405 and the ARC frames; an error for float depth");
    app.add_option("--max-pixels", args.max_pixels,
                   "pixel budget: a file declaring more pixels is refused before decoding (default 50000000)");
    app.add_option("--config", args.config_path, "Config JSON: any of its fields by name, the rest default");
    app.add_option("--n-best", args.n_best, "how many grasps to return")->capture_default_str();
    app.add_option("--json", args.json_path, "write the JSON here instead of stdout");
    app.add_option("--overlay", args.overlay_path, "draw the grasps over the RGB (or a depth picture) into this PNG");
    app.set_version_flag("--version", std::string("graspfind_cli ") + GRASPFIND_VERSION);

    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForAllHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForVersion& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        std::cerr << "graspfind_cli: " << one_line(e.what()) << " (run with --help for usage)\n";
        return 2;
    }

    try {
        return run(args, app);
    } catch (const std::invalid_argument& e) {
        std::cerr << "graspfind_cli: " << one_line(e.what()) << "\n";
        return 2;
    } catch (const std::bad_alloc&) {
        std::cerr << "graspfind_cli: out of memory\n";
        return 3;
    } catch (const cv::Exception& e) {
        if (e.code != cv::Error::StsNoMem) {
            std::cerr << "graspfind_cli: internal error: " << one_line(e.what()) << "\n";
            return 1;
        }
        std::cerr << "graspfind_cli: out of memory (" << one_line(e.err) << ")\n";
        return 3;
    } catch (const std::exception& e) {
        std::cerr << "graspfind_cli: internal error: " << one_line(e.what()) << "\n";
        return 1;
    }
}
