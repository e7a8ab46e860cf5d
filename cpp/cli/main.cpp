// graspfind_cli: reads one depth image (and optionally its RGB image), finds the n best
// parallel-jaw grasps and prints them as JSON; can also draw them over the image. Given a folder
// or a glob of depth images, writes one JSON line a frame, on --threads threads.
//
// Exit status: 0 on success, 2 on any bad input or argument (one line on stderr naming the file
// or option and the problem: a file over the pixel budget is bad input; in a folder or glob run,
// any frame that failed, after every frame's line is written), 3 when memory runs out, 1 on an
// unexpected internal error; each failure prints one line.
#include "graspfind/io.hpp"

#include "graspfind/batch.hpp"
#include "graspfind/pipeline.hpp"
#include "graspfind/search.hpp"

#include <CLI/CLI.hpp>
#include <opencv2/core/utils/logger.hpp>

#include <glob.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <exception>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <mutex>
#include <new>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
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
    int threads = 1;
    bool explain = false;
};

// What every frame of a run shares: the parsed options.
struct Settings {
    Config config;
    std::optional<Camera> camera;
    std::optional<Eigen::Matrix4d> camera_pose;
    std::optional<double> depth_scale;
    int n_best = 6;
    bool explain = false;
};

Settings settings_of(const Arguments& args, const CLI::App& app) {
    Settings s;
    s.config = args.config_path.empty() ? Config{} : graspfind::read_config(args.config_path);
    if (args.max_pixels) {
        if (*args.max_pixels < 1)
            throw std::invalid_argument("--max-pixels: must be at least 1, got " + std::to_string(*args.max_pixels));
        s.config.max_pixels = *args.max_pixels;
    }
    const char* flags[] = {"--fx", "--fy", "--cx", "--cy"};
    std::string given, missing;
    for (const char* f : flags) (app.count(f) > 0 ? given : missing) += std::string(f) + " ";
    if (!args.camera_path.empty()) {
        s.camera = graspfind::read_camera(args.camera_path);
    } else if (!given.empty() && !missing.empty()) {
        throw std::invalid_argument("camera: give all of --fx, --fy, --cx, --cy or none; missing " +
                                    missing.substr(0, missing.size() - 1));
    } else if (!given.empty()) {
        s.camera = Camera{args.fx, args.fy, args.cx, args.cy};
        graspfind::validate(*s.camera);
    }
    if (args.n_best < 1)
        throw std::invalid_argument("--n-best: must be at least 1, got " + std::to_string(args.n_best));
    s.n_best = args.n_best;
    if (!args.camera_pose.empty()) {
        if (!s.camera) throw std::invalid_argument("--camera-pose: needs a camera (--camera or --fx --fy --cx --cy)");
        s.camera_pose = graspfind::read_pose(args.camera_pose, "--camera-pose");
    }
    try {
        graspfind::check_threads(args.threads);
    } catch (const std::invalid_argument& e) {
        throw std::invalid_argument(std::string("--") + e.what());
    }
    s.depth_scale = args.depth_scale;
    s.explain = args.explain;
    return s;
}

// --explain's JSON: what find_grasp made of the frame, stage by stage (pipeline.hpp's Explanation).
json explanation_json(const graspfind::Explanation& e) {
    json search = json::object();
    for (const auto& [name, count] : graspfind::named(e.search)) search[name] = count;
    const std::string emptied_by = e.emptied_by();
    return {{"pixels", e.pixels},
            {"valid_pixels", e.valid_pixels},
            {"filled_pixels", e.filled_pixels},
            {"smoothed", e.smoothed},
            {"noise",
             {{"sigma_1m", e.noise.sigma_1m},
              {"sigma_m", e.noise.sigma_m()},
              {"reference_m", e.noise.reference_m},
              {"samples", e.noise.samples}}},
            {"support_plane_found", e.support_plane_found()},
            {"thresholds",
             {{"edge_threshold", e.edge_threshold},
              {"flatness_tolerance_m", e.flatness_tolerance_m},
              {"foreground_min_height_m", e.foreground_min_height_m}}},
            {"search", search},
            {"clearance_rejected", e.clearance_rejected},
            {"objects", e.objects},
            {"grasps", e.grasps},
            {"emptied_by", emptied_by.empty() ? json(nullptr) : json(emptied_by)},
            {"summary", e.summary()}};
}

// One frame's files: depth, and rgb ("" for none); `error` says why the frame cannot be read as
// listed (an RGB partner missing), reported in its JSON line.
struct FrameFiles {
    std::string depth;
    std::string rgb;
    std::string error;
};

json source_of(const FrameFiles& files, int n_best) {
    return {{"depth", files.depth}, {"rgb", files.rgb.empty() ? json(nullptr) : json(files.rgb)}, {"n_best", n_best}};
}

// One frame read and searched: the images (for the overlay), the grasps and their JSON document,
// with the explanation under "explanation" when asked.
struct FrameResult {
    graspfind::DepthImage depth;
    graspfind::RgbImage rgb;
    std::vector<graspfind::Grasp> grasps;
    graspfind::Explanation explanation;
    json document;
};

FrameResult detect(const FrameFiles& files, const Settings& s, graspfind::Workspace& workspace) {
    if (!files.error.empty()) throw std::invalid_argument(files.error);
    FrameResult r;
    r.depth = graspfind::read_depth(files.depth, s.depth_scale, s.config.max_pixels);
    if (!files.rgb.empty()) {
        r.rgb = graspfind::read_rgb(files.rgb, s.config.max_pixels);
        if (r.rgb.rows() != r.depth.rows() || r.rgb.cols() != r.depth.cols()) {
            throw std::invalid_argument(files.rgb + ": rgb shape " + shape(r.rgb.rows(), r.rgb.cols()) +
                                        " does not match depth " + files.depth + " " +
                                        shape(r.depth.rows(), r.depth.cols()));
        }
    }
    r.grasps =
        graspfind::find_grasp(r.depth.view(), r.rgb.view(), s.camera, s.config, s.n_best, workspace, &r.explanation);
    if (s.camera_pose) graspfind::attach_world_poses(r.grasps, *s.camera_pose);
    r.document = graspfind::grasps_document(r.grasps, r.depth.rows(), r.depth.cols(), s.camera, s.camera_pose,
                                            source_of(files, s.n_best));
    if (s.explain) r.document["explanation"] = explanation_json(r.explanation);
    return r;
}

// One frame: the JSON document (pretty) to stdout or --json, the overlay where asked, and with
// --explain the explanation's summary on stderr (stdout stays JSON).
int run_one(const Arguments& args, const Settings& settings) {
    const FrameResult r = detect({args.depth_path, args.rgb_path, ""}, settings, graspfind::thread_workspace());
    const std::string text = r.document.dump(2) + "\n";
    if (!args.overlay_path.empty()) {
        const cv::Mat background = r.rgb.data.empty() ? graspfind::depth_picture(r.depth) : r.rgb.data;
        graspfind::write_png(args.overlay_path, graspfind::draw_grasps(background, r.grasps));
    }
    if (settings.explain) std::cerr << r.explanation.summary() << "\n";
    if (args.json_path.empty()) {
        std::cout << text;
    } else {
        graspfind::write_text(args.json_path, text);
        std::cout << r.grasps.size() << " grasps written to " << args.json_path << "\n";
    }
    return 0;
}

// ---- many frames: a folder or a glob, one JSON line a frame ----------------------------------

bool has_wildcard(const std::string& s) {
    return s.find_first_of("*?[") != std::string::npos;
}

// A folder or a glob, not one file: what switches the CLI to JSON lines.
bool is_many(const std::string& path) {
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec)) return true;
    return has_wildcard(path) && !std::filesystem::exists(path, ec);
}

std::string lower_extension(const std::filesystem::path& p) {
    std::string ext = p.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return ext;
}

// The files of a folder (not its subfolders) with one of the extensions, sorted by name.
std::vector<std::string> folder_files(const std::string& folder, std::initializer_list<const char*> extensions) {
    std::vector<std::string> out;
    for (const auto& entry : std::filesystem::directory_iterator(folder)) {
        if (!entry.is_regular_file()) continue;
        const std::string ext = lower_extension(entry.path());
        if (std::any_of(extensions.begin(), extensions.end(), [&](const char* e) { return ext == e; }))
            out.push_back(entry.path().string());
    }
    std::sort(out.begin(), out.end());
    return out;
}

// The files a glob matches (POSIX glob(3); folders left out), sorted by name.
std::vector<std::string> glob_files(const std::string& pattern) {
    glob_t g{};
    const int status = ::glob(pattern.c_str(), GLOB_MARK, nullptr, &g);
    std::vector<std::string> out;
    if (status == 0) {
        for (std::size_t i = 0; i < g.gl_pathc; ++i) {
            const std::string path = g.gl_pathv[i];
            if (!path.empty() && path.back() != '/') out.push_back(path);
        }
    }
    globfree(&g);
    if (status != 0 && status != GLOB_NOMATCH)
        throw std::invalid_argument(pattern + ": cannot read the glob's folders");
    std::sort(out.begin(), out.end());
    return out;
}

// The texts a pattern's '*'s match in path ('*' does not cross '/'), or nothing when it does not match.
bool star_texts(const char* p, const char* s, std::vector<std::string>& texts) {
    if (*p == '\0') return *s == '\0';
    if (*p != '*') return *p == *s && star_texts(p + 1, s + 1, texts);
    for (const char* e = s;; ++e) {
        texts.emplace_back(s, e);
        if (star_texts(p + 1, e, texts)) return true;
        texts.pop_back();
        if (*e == '\0' || *e == '/') return false;
    }
}

std::string pairing_key(const std::string& pattern, const std::string& path) {
    std::vector<std::string> texts;
    star_texts(pattern.c_str(), path.c_str(), texts);
    std::string key;
    for (const std::string& t : texts) key += t + '\0';
    return key;
}

constexpr std::initializer_list<const char*> kDepthExtensions = {".png", ".tif", ".tiff", ".exr", ".npy"};
constexpr std::initializer_list<const char*> kRgbExtensions = {".png", ".jpg", ".jpeg", ".npy"};

// The frames of a folder or glob run, each with its RGB partner (README "Many frames"): in an
// RGB folder the file of the same stem; in an RGB glob the match whose '*'s match the same texts
// as the depth glob's.
std::vector<FrameFiles> frames_of(const std::string& depth_arg, const std::string& rgb_arg) {
    const bool depth_folder = std::filesystem::is_directory(depth_arg);
    std::vector<FrameFiles> frames;
    for (const std::string& d : depth_folder ? folder_files(depth_arg, kDepthExtensions) : glob_files(depth_arg))
        frames.push_back({d, "", ""});
    if (frames.empty())
        throw std::invalid_argument(depth_arg + ": no depth files " + (depth_folder ? "in the folder" : "match"));
    if (rgb_arg.empty()) return frames;

    std::map<std::string, std::vector<std::string>> partners;  // key -> RGB files
    std::function<std::string(const std::string&)> key_of;
    if (std::filesystem::is_directory(rgb_arg)) {
        for (const std::string& r : folder_files(rgb_arg, kRgbExtensions))
            partners[std::filesystem::path(r).stem().string()].push_back(r);
        key_of = [](const std::string& d) { return std::filesystem::path(d).stem().string(); };
    } else if (has_wildcard(rgb_arg) && !depth_folder) {
        const auto stars = [](const std::string& p) { return std::count(p.begin(), p.end(), '*'); };
        if (rgb_arg.find_first_of("?[") != std::string::npos || depth_arg.find_first_of("?[") != std::string::npos ||
            stars(rgb_arg) != stars(depth_arg))
            throw std::invalid_argument(
                "rgb: pairing an RGB glob with a depth glob takes '*' wildcards only, as many "
                "in each; got " +
                depth_arg + " and " + rgb_arg);
        for (const std::string& r : glob_files(rgb_arg)) partners[pairing_key(rgb_arg, r)].push_back(r);
        key_of = [&depth_arg](const std::string& d) { return pairing_key(depth_arg, d); };
    } else {
        throw std::invalid_argument("rgb: " + rgb_arg +
                                    " is no folder; with many depth frames give an RGB folder, or an RGB glob with a "
                                    "depth glob");
    }
    for (FrameFiles& f : frames) {
        const auto it = partners.find(key_of(f.depth));
        if (it == partners.end()) {
            f.error = f.depth + ": no RGB partner in " + rgb_arg;
        } else if (it->second.size() > 1) {
            f.error = f.depth + ": more than one RGB partner in " + rgb_arg + " (" + it->second[0] + ", " +
                      it->second[1] + ")";
        } else {
            f.rgb = it->second.front();
        }
    }
    return frames;
}

// Writes each frame's line (and its error, on stderr) in frame order as soon as every earlier
// frame's is written, whichever thread finishes first.
class OrderedLines {
public:
    OrderedLines(std::size_t count, std::ostream& out) : lines_(count), out_(out) {}
    void put(std::size_t i, std::string line, std::string error) {
        const std::lock_guard<std::mutex> lock(mutex_);
        lines_[i] = {std::move(line), std::move(error)};
        for (; next_ < lines_.size() && lines_[next_]; ++next_) {
            if (!lines_[next_]->second.empty()) graspfind::write_stderr_line("graspfind_cli: " + lines_[next_]->second);
            out_ << lines_[next_]->first << "\n" << std::flush;
            lines_[next_] = std::pair<std::string, std::string>{};  // written: keep no copy
        }
    }

private:
    std::vector<std::optional<std::pair<std::string, std::string>>> lines_;
    std::size_t next_ = 0;
    std::mutex mutex_;
    std::ostream& out_;
};

// A folder or glob of frames on --threads threads (graspfind::for_each_frame, the runner behind
// find_grasp_batch): one JSON line a frame, in the listed order. A frame that cannot be read or
// searched gets a line with "error" and one line on stderr; the run goes on and exits 2.
int run_many(const Arguments& args, const Settings& settings) {
    if (!args.overlay_path.empty())
        throw std::invalid_argument("--overlay: draws one frame; not for a folder or glob of depth");
    const std::vector<FrameFiles> frames = frames_of(args.depth_path, args.rgb_path);
    std::ofstream file;
    if (!args.json_path.empty()) {
        file.open(args.json_path);
        if (!file) throw std::invalid_argument(args.json_path + ": cannot write");
    }
    OrderedLines lines(frames.size(), args.json_path.empty() ? std::cout : file);
    std::atomic<int> failed{0};
    graspfind::for_each_frame(frames.size(), args.threads, [&](std::size_t i, graspfind::Workspace& workspace) {
        try {
            lines.put(i, detect(frames[i], settings, workspace).document.dump(), "");
        } catch (const std::invalid_argument& e) {
            const json line = {{"schema", graspfind::kGraspsSchema},
                               {"schema_version", graspfind::kGraspsSchemaVersion},
                               {"source", source_of(frames[i], settings.n_best)},
                               {"error", one_line(e.what())}};
            lines.put(i, line.dump(), one_line(e.what()));
            ++failed;
        }
    });
    if (!args.json_path.empty()) {
        file.close();
        if (!file) throw std::invalid_argument(args.json_path + ": cannot write");
        std::cout << frames.size() << " frames written to " << args.json_path << " (" << failed << " with errors)\n";
    }
    return failed > 0 ? 2 : 0;
}

int run(const Arguments& args, const CLI::App& app) {
    const Settings settings = settings_of(args, app);
    return is_many(args.depth_path) ? run_many(args, settings) : run_one(args, settings);
}

}  // namespace

int main(int argc, char** argv) {
    cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);  // errors are ours to report

    CLI::App app{
        "Find parallel-jaw grasps in one depth image (and its RGB image), analytically.\n"
        "Depth: 16-bit PNG in millimetres (or --depth-scale metres a unit), float32 TIFF/EXR in metres, or .npy\n"
        "(float32/float64 metres, uint16 as a 16-bit PNG). RGB: 8-bit PNG or JPEG of the same size, or a uint8\n"
        "(H, W, 3) .npy. Prints the grasps as JSON; for a folder or glob of frames, one JSON line a frame.",
        "graspfind_cli"};
    Arguments args;
    app.add_option("depth", args.depth_path,
                   "depth image; or a folder or a (quoted) glob of them: one JSON line a frame (JSONL)")
        ->required();
    app.add_option("rgb", args.rgb_path,
                   "RGB image of the same size; with a folder or glob of depth, an RGB folder (partner: the same "
                   "file stem) or an RGB glob (partner: the same texts under each '*')");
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
    app.add_option("--threads", args.threads, "threads for a folder or glob of frames, 1 to 256")
        ->capture_default_str();
    app.add_flag("--explain", args.explain,
                 "add what each stage made of the frame (counts, rejections by test, noise, thresholds, the stage "
                 "that emptied it) to the JSON as \"explanation\"; for one frame also its summary on stderr");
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
