// graspfind_cpp: the C++ core for Python. Converts types, checks what crosses the boundary and
// releases the GIL; the logic stays in the core.
#include "graspfind/batch.hpp"
#include "graspfind/geometry.hpp"
#include "graspfind/gradient.hpp"
#include "graspfind/io.hpp"
#include "graspfind/pipeline.hpp"
#include "graspfind/score.hpp"
#include "graspfind/search.hpp"
#include "graspfind/select.hpp"
#include "graspfind/units.hpp"

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cstring>
#include <sstream>
#include <string>

namespace py = pybind11;
using namespace py::literals;
using namespace graspfind;

namespace {

// Each argument is described once and reused in every docstring.
constexpr const char* kDepthDoc =
    "depth: (H, W) float32 or float64 array of z-depths in metres; 0, NaN, inf and negatives mean "
    "'no reading'. Any strides (C, Fortran, slices) are read without a copy.";
constexpr const char* kRgbDoc = "rgb: (H, W, 3) uint8 array in RGB order, the same H and W as depth, or None.";
constexpr const char* kCameraDoc =
    "camera: Camera (pinhole, OpenCV axes) or None. With a camera, pixel sizes come from each candidate's depth "
    "and grasps get width_m and pose.";
constexpr const char* kConfigDoc = "config: Config, or None for the defaults (the report's values).";
constexpr const char* kNBestDoc = "n_best: how many grasps, at least 1.";
constexpr const char* kCameraPoseDoc =
    "camera_pose: the camera's 4x4 pose in the world (camera to world, rigid), or None; with it every grasp also "
    "gets pose_world = camera_pose @ pose.";
constexpr const char* kMetricDepthDoc =
    "depth: (H, W) float32 or float64 array of z-depths in metres (0, NaN, inf and negatives mean 'no reading'), "
    "or uint16 sensor units with depth_scale. Any strides are read without a copy.";
constexpr const char* kDepthScaleDoc =
    "depth_scale: metres per unit of uint16 depth (0.001 for millimetres: most RealSense and Kinect streams; "
    "0.0001 for the RealSense D405 and the ARC frames); required for uint16 depth, None for float depth.";

std::string doc(const std::string& what, std::initializer_list<const char*> args) {
    std::string out = what + "\n\nArgs:\n";
    for (const char* a : args) out += std::string("    ") + a + "\n";
    return out;
}

std::string shape_of(const py::array& a) {
    std::ostringstream s;
    s << "(";
    for (py::ssize_t i = 0; i < a.ndim(); ++i) s << (i ? ", " : "") << a.shape(i);
    s << (a.ndim() == 1 ? ",)" : ")");
    return s.str();
}

std::string dtype_of(const py::array& a) {
    return py::str(a.dtype()).cast<std::string>();
}

// Whether the array's elements are native T. By numpy's equivalence, not by dtype identity: an
// unpickled or otherwise rebuilt float32 array carries its own dtype object, equal but not the same.
template <typename T>
bool is_of(const py::array& a) {
    return py::isinstance<py::array_t<T>>(a);
}

int checked_dim(py::ssize_t n, const char* name) {
    if (n > 1'000'000) throw py::value_error(std::string(name) + ": dimension " + std::to_string(n) + " is too large");
    return static_cast<int>(n);
}

// A view over a caller's depth array, built while the GIL is held. The array must outlive it.
DepthView depth_view(const py::array& depth) {
    if (depth.ndim() != 2) {
        throw py::value_error("depth: expected a 2-D (H, W) array, got shape " + shape_of(depth));
    }
    DepthView v;
    if (is_of<float>(depth)) {
        v.type = DepthType::float32;
    } else if (is_of<double>(depth)) {
        v.type = DepthType::float64;
    } else {
        throw py::value_error("depth: dtype " + dtype_of(depth) +
                              " is not supported; pass metres as float32 or float64 (or uint16 with depth_scale, "
                              "to find_grasp and find_candidates)");
    }
    v.rows = checked_dim(depth.shape(0), "depth");
    v.cols = checked_dim(depth.shape(1), "depth");
    if (v.rows == 0 || v.cols == 0) throw py::value_error("depth: the image is empty, shape " + shape_of(depth));
    v.data = depth.data();
    v.row_stride = depth.strides(0);
    v.col_stride = depth.strides(1);
    return v;
}

// Depth in metres for the core, from float depth (viewed in place) or uint16 depth with a
// depth_scale (converted to float32 metres by convert(), which needs no GIL). Built while the GIL
// is held; the array must outlive it.
struct MetricDepth {
    DepthView view;
    Uint16DepthView units;  //!< data set for uint16 depth, until convert()
    double depth_scale = 0.0;
    std::vector<float> converted;

    void convert() {
        if (units.data == nullptr) return;
        converted = depth_to_metres(units, depth_scale);
        view = view_of(converted, units.rows, units.cols);
    }
};

MetricDepth metric_depth(const py::array& depth, const std::optional<double>& depth_scale, const Config& config) {
    MetricDepth m;
    if (!is_of<std::uint16_t>(depth)) {
        m.view = depth_view(depth);
        if (depth_scale) {
            throw py::value_error("depth_scale: only for uint16 depth; " + dtype_of(depth) +
                                  " depth is metres already (pass depth_scale=None)");
        }
        return m;
    }
    if (depth.ndim() != 2) throw py::value_error("depth: expected a 2-D (H, W) array, got shape " + shape_of(depth));
    if (!depth_scale) {
        throw py::value_error(
            "depth: uint16 depth needs depth_scale, the metres per unit: 0.001 for millimetres (most RealSense and "
            "Kinect streams), 0.0001 for 0.1 mm (RealSense D405, ARC frames)");
    }
    validate_depth_scale(*depth_scale);
    m.units = {depth.data(), checked_dim(depth.shape(0), "depth"), checked_dim(depth.shape(1), "depth"),
               depth.strides(0), depth.strides(1)};
    if (m.units.rows == 0 || m.units.cols == 0) {
        throw py::value_error("depth: the image is empty, shape " + shape_of(depth));
    }
    check_pixel_budget(m.units.rows, m.units.cols, config);  // before converting allocates
    m.depth_scale = *depth_scale;
    return m;
}

RgbView rgb_view(const py::object& rgb_obj) {
    if (rgb_obj.is_none()) return RgbView{};
    if (!py::isinstance<py::array>(rgb_obj)) {
        throw py::value_error("rgb: expected a numpy array or None, got " +
                              py::str(py::type::of(rgb_obj)).cast<std::string>());
    }
    const auto rgb = rgb_obj.cast<py::array>();
    if (rgb.ndim() != 3 || rgb.shape(2) != 3) {
        throw py::value_error("rgb: expected an (H, W, 3) array, got shape " + shape_of(rgb));
    }
    if (!is_of<std::uint8_t>(rgb)) {
        throw py::value_error("rgb: dtype " + dtype_of(rgb) + " is not supported; pass uint8");
    }
    RgbView v;
    v.rows = checked_dim(rgb.shape(0), "rgb");
    v.cols = checked_dim(rgb.shape(1), "rgb");
    v.data = static_cast<const std::uint8_t*>(rgb.data());
    v.row_stride = rgb.strides(0);
    v.col_stride = rgb.strides(1);
    v.channel_stride = rgb.strides(2);
    return v;
}

py::array_t<float> to_numpy(const cv::Mat1f& m) {
    py::array_t<float> out({m.rows, m.cols});
    auto w = out.mutable_unchecked<2>();
    for (int r = 0; r < m.rows; ++r)
        for (int c = 0; c < m.cols; ++c) w(r, c) = m(r, c);
    return out;
}

// Explanation and its noise estimate: what find_grasp_explained returns beside the grasps.
void bind_explanation(py::module_& m) {
    py::class_<NoiseEstimate>(m, "NoiseEstimate", "The frame's depth noise, sigma(z) = sigma_1m * z^2.")
        .def_readonly("sigma_1m", &NoiseEstimate::sigma_1m, "metres of axial noise at 1 m")
        .def_readonly("reference_m", &NoiseEstimate::reference_m, "median depth of the samples")
        .def_readonly("samples", &NoiseEstimate::samples)
        .def_property_readonly("sigma_m", &NoiseEstimate::sigma_m, "the noise at reference_m")
        .def("sigma_at", &NoiseEstimate::sigma_at, "z"_a)
        .def("__repr__", [](const NoiseEstimate& n) {
            std::ostringstream s;
            s << "NoiseEstimate(sigma_m=" << n.sigma_m() << ", reference_m=" << n.reference_m
              << ", samples=" << n.samples << ")";
            return s.str();
        });
    py::class_<Explanation>(m, "Explanation", "What find_grasp made of one frame, stage by stage.")
        .def_readonly("pixels", &Explanation::pixels)
        .def_readonly("valid_pixels", &Explanation::valid_pixels)
        .def_readonly("filled_pixels", &Explanation::filled_pixels)
        .def_readonly("smoothed", &Explanation::smoothed)
        .def_readonly("noise", &Explanation::noise)
        .def_property_readonly("support_plane_found", &Explanation::support_plane_found)
        .def_property_readonly(
            "support_plane",
            [](const Explanation& e) -> std::optional<std::tuple<double, double, double>> {
                if (!e.support_plane.found) return std::nullopt;
                return std::make_tuple(e.support_plane.a, e.support_plane.b, e.support_plane.c);
            },
            "the supporting plane as (a, b, c), 1/z = a u + b v + c in pixels (any pinhole camera), or None")
        .def_readonly("edge_threshold", &Explanation::edge_threshold)
        .def_readonly("flatness_tolerance_m", &Explanation::flatness_tolerance_m)
        .def_readonly("foreground_min_height_m", &Explanation::foreground_min_height_m)
        .def_readonly("clearance_margin_m", &Explanation::clearance_margin_m,
                      "the fingers' margin a side as used: the config's, plus a sensor's blended band")
        .def_readonly("clearance_rejected", &Explanation::clearance_rejected,
                      "candidates dropped before scoring, the fingers not fitting (require_clearance)")
        .def_readonly("clearance_tested", &Explanation::clearance_tested,
                      "candidates whose fingers were tested as the grasps were chosen (require_clearance off)")
        .def_readonly("clearance_failed", &Explanation::clearance_failed,
                      "of those, the ones that did not fit: each gave its place to the next")
        .def_readonly("objects", &Explanation::objects)
        .def_readonly("grasps", &Explanation::grasps)
        .def_property_readonly(
            "search",
            [](const Explanation& e) {
                py::dict d;
                for (const auto& [name, count] : named(e.search)) d[name] = count;
                return d;
            },
            "the search's counts: edge pixels, each test's rejections, candidates")
        .def_property_readonly("emptied_by", &Explanation::emptied_by,
                               "the stage that left nothing ('depth', 'edges', 'search'), or ''")
        .def("summary", &Explanation::summary)
        .def("__str__", &Explanation::summary);
}

Config config_or_default(const std::optional<Config>& config) {
    return config.value_or(Config{});
}

py::tuple pair(const Eigen::Vector2d& p) {
    return py::make_tuple(p.x(), p.y());
}
py::tuple pair(const Eigen::Vector2i& p) {
    return py::make_tuple(p.x(), p.y());
}

template <typename T>
std::string repr_candidate(const char* name, const T& c, const std::string& extra) {
    std::ostringstream s;
    s.precision(4);
    s << name << "(center=(" << c.center.x() << ", " << c.center.y() << "), angle=" << c.angle
      << ", width_px=" << c.width_px << ", object_id=" << c.object_id << extra << ")";
    return s.str();
}

template <typename Class>
void bind_candidate_fields(Class& cls) {
    using T = typename Class::type;
    cls.def_property_readonly(
           "center", [](const T& c) { return pair(c.center); }, "(u, v) pixels")
        .def_readonly("angle", &T::angle, "rad in [0, pi); the jaws close along (sin, -cos) in pixels")
        .def_readonly("width_px", &T::width_px)
        .def_property_readonly(
            "p1", [](const T& c) { return pair(c.p1); }, "first contact (u, v)")
        .def_property_readonly(
            "p2", [](const T& c) { return pair(c.p2); }, "second contact (u, v)")
        .def_readonly("depth", &T::depth, "metres at the centre")
        .def_readonly("object_id", &T::object_id)
        .def_readonly("pre_grasp_opening_m", &T::pre_grasp_opening_m,
                      "the jaws' opening before they descend, or None without a camera (clearance stage)")
        .def_readonly("pre_grasp_opening_px", &T::pre_grasp_opening_px, "the same in pixels")
        .def_readonly("closing_depth_m", &T::closing_depth_m,
                      "how far below the contacts the fingertips get, at most finger_depth_m")
        .def_readonly("clearance_passed", &T::clearance_passed, "both fingers reach finger_depth_m unobstructed");
}

// ---- cameras, poses, JSON and pickling (issue 14) -------------------------------------------

// A Python value as JSON: dicts, sequences (lists, tuples, numpy arrays by tolist()), numbers,
// strings and None; anything else by its str() (a RealSense distortion model, say), which the
// reader then rejects by the field's name if it is not what the field takes.
Json json_of(const py::handle& obj) {
    if (obj.is_none()) return nullptr;
    if (py::isinstance<py::bool_>(obj)) return obj.cast<bool>();
    if (py::isinstance<py::int_>(obj)) return obj.cast<std::int64_t>();
    if (py::isinstance<py::float_>(obj)) return obj.cast<double>();
    if (py::isinstance<py::str>(obj)) return obj.cast<std::string>();
    if (py::isinstance<py::dict>(obj)) {
        Json j = Json::object();
        for (const auto& item : obj.cast<py::dict>()) j[py::str(item.first).cast<std::string>()] = json_of(item.second);
        return j;
    }
    if (py::hasattr(obj, "tolist")) return json_of(obj.attr("tolist")());
    if (py::isinstance<py::list>(obj) || py::isinstance<py::tuple>(obj)) {
        Json j = Json::array();
        for (const auto& item : obj) j.push_back(json_of(item));
        return j;
    }
    return py::str(obj).cast<std::string>();
}

// JSON text, or a ValueError starting with `who`.
Json parse_text(const std::string& text, const char* who) {
    try {
        return Json::parse(text);
    } catch (const Json::parse_error& e) {
        throw py::value_error(std::string(who) + ": not JSON: " + e.what());
    }
}

// The fields of a camera given as a dict, as JSON text, or as an object with those attributes
// (a ROS message, an Open3D intrinsic, pyrealsense2 intrinsics: duck-typed, none of them imported).
Json camera_fields(const py::handle& obj, std::initializer_list<const char*> names) {
    if (py::isinstance<py::dict>(obj)) return json_of(obj);
    if (py::isinstance<py::str>(obj)) return parse_text(obj.cast<std::string>(), "camera");
    Json j = Json::object();
    for (const char* name : names) {
        if (py::hasattr(obj, name)) j[name] = json_of(obj.attr(name));
    }
    return j;
}

Eigen::Matrix4d matrix4_of(const py::object& obj, const char* name) {
    const auto a = py::module_::import("numpy").attr("asarray")(obj, "dtype"_a = "float64").cast<py::array>();
    if (a.ndim() != 2 || a.shape(0) != 4 || a.shape(1) != 4) {
        throw py::value_error(std::string(name) + ": expected a 4x4 array, got shape " + shape_of(a));
    }
    const auto cells = a.cast<py::array_t<double>>().unchecked<2>();
    Eigen::Matrix4d m;
    for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) m(r, c) = cells(r, c);
    check_rigid(m, name);
    return m;
}

py::object optional_matrix(const std::optional<Eigen::Matrix4d>& m) {
    return m ? py::cast(*m) : py::none();
}

py::object position_of(const std::optional<Eigen::Matrix4d>& m) {
    if (!m) return py::none();
    return py::cast(Eigen::Vector3d(m->topRightCorner<3, 1>()));
}

py::object quaternion_of(const std::optional<Eigen::Matrix4d>& m) {
    if (!m) return py::none();
    return py::cast(quaternion_xyzw(m->topLeftCorner<3, 3>()));
}

// Each pickled state starts with its schema version; a newer one than this build knows is named.
constexpr int kPickleVersion = 1;       // Config, Camera and Candidate
constexpr int kGraspPickleVersion = 2;  // 2 added the clearance fields (clearance.hpp) to version 1's 14 items

// The state's schema version, checked against the newest this build reads and against its size.
int check_state(const py::tuple& state, const char* type, int newest, std::size_t size_of_version(int)) {
    if (state.size() < 1) throw py::value_error(std::string(type) + ": empty pickle state");
    const int version = state[0].cast<int>();
    if (version > newest) {
        throw py::value_error(std::string(type) + ": pickled with schema version " + std::to_string(version) +
                              ", newer than this graspfind reads (" + std::to_string(newest) + "); upgrade graspfind");
    }
    const std::size_t size = size_of_version(version);
    if (state.size() != size) {
        throw py::value_error(std::string(type) + ": pickle state of schema version " + std::to_string(version) +
                              " has " + std::to_string(state.size()) + " items, expected " + std::to_string(size));
    }
    return version;
}

template <std::size_t Size>
void check_state(const py::tuple& state, const char* type) {
    check_state(state, type, kPickleVersion, [](int) { return Size; });
}

Config config_of_fields(const py::kwargs& fields) {
    const Json names = to_json(Config{});
    py::object obj = py::cast(Config{});
    for (const auto& item : fields) {
        const std::string key = py::str(item.first).cast<std::string>();
        if (!names.contains(key)) throw py::value_error("Config: unknown field '" + key + "'");
        try {
            obj.attr(key.c_str()) = item.second;
        } catch (py::error_already_set& e) {
            throw py::value_error("config: " + key + ": cannot take " + py::repr(item.second).cast<std::string>());
        }
    }
    Config c = obj.cast<Config>();
    validate(c);
    return c;
}

// A candidate's state: (version, center, angle, width_px, p1, p2, depth, object_id, then the
// clearance fields pre_grasp_opening_m, pre_grasp_opening_px, closing_depth_m, clearance_passed).
// A grasp's: the same without the clearance fields, then score, support, quality, width_m, pose,
// pose_world, and the clearance fields last (version 1 ended before them).
py::tuple clearance_state(const Candidate& c) {
    return py::make_tuple(c.pre_grasp_opening_m, c.pre_grasp_opening_px, c.closing_depth_m, c.clearance_passed);
}

void set_clearance_of_state(Candidate& c, const py::tuple& t, std::size_t at) {
    c.pre_grasp_opening_m = t[at].cast<std::optional<double>>();
    c.pre_grasp_opening_px = t[at + 1].cast<double>();
    c.closing_depth_m = t[at + 2].cast<double>();
    c.clearance_passed = t[at + 3].cast<bool>();
}

void set_candidate_of_state(Candidate& c, const py::tuple& t) {
    const auto center = t[1].cast<std::pair<double, double>>();
    const auto p1 = t[4].cast<std::pair<int, int>>(), p2 = t[5].cast<std::pair<int, int>>();
    c.center = {center.first, center.second};
    c.angle = t[2].cast<double>();
    c.width_px = t[3].cast<double>();
    c.p1 = {p1.first, p1.second};
    c.p2 = {p2.first, p2.second};
    c.depth = t[6].cast<double>();
    c.object_id = t[7].cast<int>();
}

py::tuple candidate_state(const Candidate& c) {
    return py::make_tuple(kPickleVersion, pair(c.center), c.angle, c.width_px, pair(c.p1), pair(c.p2), c.depth,
                          c.object_id) +
           clearance_state(c);
}

Candidate candidate_of_state(const py::tuple& t) {
    check_state<12>(t, "Candidate");
    Candidate c;
    set_candidate_of_state(c, t);
    set_clearance_of_state(c, t, 8);
    return c;
}

py::tuple grasp_state(const Grasp& g) {
    return py::make_tuple(kGraspPickleVersion, pair(g.center), g.angle, g.width_px, pair(g.p1), pair(g.p2), g.depth,
                          g.object_id, g.score, g.support, g.quality, g.width_m, optional_matrix(g.pose),
                          optional_matrix(g.pose_world)) +
           clearance_state(g);
}

Grasp grasp_of_state(const py::tuple& t) {
    const int version =
        check_state(t, "Grasp", kGraspPickleVersion, [](int v) { return v == 1 ? std::size_t{14} : std::size_t{18}; });
    Grasp g;
    set_candidate_of_state(g, t);
    g.score = t[8].cast<double>();
    g.support = t[9].cast<int>();
    g.quality = t[10].cast<double>();
    g.width_m = t[11].cast<std::optional<double>>();
    g.pose = t[12].cast<std::optional<Eigen::Matrix4d>>();
    g.pose_world = t[13].cast<std::optional<Eigen::Matrix4d>>();
    if (version >= 2) set_clearance_of_state(g, t, 14);  // version 1 kept none: the defaults stand
    return g;
}

// ---- the overlay (issue 14): cpp/io draws it for the CLI and for Python alike ---------------

// An (H, W, 3) or (H, W) uint8 image as a cv::Mat copy (draw_grasps copies it anyway).
cv::Mat image_of(const py::array& image) {
    const bool rgb = image.ndim() == 3 && image.shape(2) == 3, grey = image.ndim() == 2;
    if (!(rgb || grey) || !is_of<std::uint8_t>(image)) {
        throw py::value_error("image: expected an (H, W, 3) or (H, W) uint8 array, got shape " + shape_of(image) + " " +
                              dtype_of(image));
    }
    const auto c = py::array_t<std::uint8_t, py::array::c_style>::ensure(image);
    const int rows = checked_dim(image.shape(0), "image"), cols = checked_dim(image.shape(1), "image");
    return cv::Mat(rows, cols, rgb ? CV_8UC3 : CV_8UC1, const_cast<std::uint8_t*>(c.data())).clone();
}

py::array_t<std::uint8_t> numpy_of(const cv::Mat& rgb) {
    py::array_t<std::uint8_t> out({rgb.rows, rgb.cols, 3});
    for (int r = 0; r < rgb.rows; ++r) {
        std::memcpy(out.mutable_data(r), rgb.ptr(r), static_cast<std::size_t>(rgb.cols) * 3);
    }
    return out;
}

// ---- batches (issue 16) ---------------------------------------------------------------------

// The items of a batch argument, one a frame: a sequence (list, tuple) or an array whose first
// axis is the frames (`frame_ndim` + 1 dimensions).
std::vector<py::object> items_of(const py::object& obj, const char* name, int frame_ndim) {
    if (py::isinstance<py::array>(obj)) {
        const auto a = obj.cast<py::array>();
        if (a.ndim() != frame_ndim + 1) {
            throw py::value_error(std::string(name) + ": expected a sequence of frames or a " +
                                  std::to_string(frame_ndim + 1) +
                                  "-D array whose first axis is the frames, got shape " + shape_of(a));
        }
    } else if (py::isinstance<py::str>(obj) || py::isinstance<py::bytes>(obj) || !py::isinstance<py::sequence>(obj)) {
        throw py::value_error(std::string(name) + ": expected a sequence of frames (arrays), got " +
                              py::str(py::type::of(obj)).cast<std::string>());
    }
    std::vector<py::object> items;
    for (const auto& item : obj) items.push_back(py::reinterpret_borrow<py::object>(item));
    return items;
}

// A batch argument given once for all frames (`is_one`) or as one item (or None) per frame.
template <typename T, typename IsOne, typename Convert>
std::vector<std::optional<T>> per_frame(const py::object& obj, std::size_t frames, const char* name, IsOne is_one,
                                        Convert convert) {
    if (obj.is_none()) return std::vector<std::optional<T>>(frames);
    if (is_one(obj)) return std::vector<std::optional<T>>(frames, convert(obj, std::string(name)));
    const std::vector<py::object> items = items_of(obj, name, 2);
    if (items.size() != frames) {
        throw py::value_error(std::string(name) + ": " + std::to_string(items.size()) + " items for " +
                              std::to_string(frames) + " frames (give one for all, or one per frame)");
    }
    std::vector<std::optional<T>> out(frames);
    for (std::size_t i = 0; i < frames; ++i) {
        if (!items[i].is_none()) out[i] = convert(items[i], std::string(name) + "[" + std::to_string(i) + "]");
    }
    return out;
}

// A 4x4 pose is one for all frames: a 2-D array, or a sequence whose first item is a row of numbers.
bool is_one_pose(const py::object& obj) {
    if (py::isinstance<py::array>(obj)) return obj.cast<py::array>().ndim() == 2;
    if (!py::isinstance<py::sequence>(obj) || py::isinstance<py::str>(obj) || py::len(obj) == 0) return false;
    const py::object first = obj.cast<py::sequence>()[0];
    return py::isinstance<py::sequence>(first) && py::len(first) > 0 &&
           !py::isinstance<py::sequence>(first.cast<py::sequence>()[0]);
}

// Runs a check of frame i, naming the frame in its error.
template <typename Check>
void check_frame(std::size_t i, Check check) {
    try {
        check();
    } catch (const py::value_error& e) {
        throw py::value_error("frame " + std::to_string(i) + ": " + e.what());
    } catch (const std::invalid_argument& e) {
        throw py::value_error("frame " + std::to_string(i) + ": " + e.what());
    }
}

// find_grasp and find_grasp_explained: the arguments checked (depth in metres or uint16 with its
// scale, a pose only with a camera), the search run without the GIL, world poses attached where
// camera_pose is given, and each stage explained where `explanation` is given.
std::vector<Grasp> find_grasp_checked(const py::array& depth, const py::object& rgb,
                                      const std::optional<Camera>& camera, const std::optional<Config>& config,
                                      int n_best, const py::object& camera_pose,
                                      const std::optional<double>& depth_scale, Explanation* explanation) {
    const Config cfg = config_or_default(config);
    MetricDepth d = metric_depth(depth, depth_scale, cfg);
    const RgbView c = rgb_view(rgb);
    std::optional<Eigen::Matrix4d> to_world;
    if (!camera_pose.is_none()) {
        if (!camera) throw py::value_error("camera_pose: needs a camera (the poses come from it)");
        to_world = matrix4_of(camera_pose, "camera_pose");
    }
    std::vector<Grasp> grasps;
    {
        py::gil_scoped_release release;  // only core work inside: no py:: objects
        d.convert();
        grasps = find_grasp(d.view, c, camera, cfg, n_best, thread_workspace(), explanation);
        if (to_world) attach_world_poses(grasps, *to_world);
    }
    return grasps;
}

}  // namespace

PYBIND11_MODULE(graspfind_cpp, m) {
    m.doc() = "graspfind: fast analytic parallel-jaw grasps from one depth image (the report's findGrasp).";
    m.attr("__version__") = GRASPFIND_VERSION;
    // std::bad_alloc is a MemoryError already; so is OpenCV's out-of-memory error.
    py::register_exception_translator([](std::exception_ptr p) {
        try {
            if (p) std::rethrow_exception(p);
        } catch (const cv::Exception& e) {
            if (e.code != cv::Error::StsNoMem) throw;
            PyErr_SetString(PyExc_MemoryError, e.what());
        }
    });

    py::class_<Camera>(m, "Camera",
                       "Pinhole intrinsics in pixels, OpenCV axes (x right, y down, z forward), for undistorted "
                       "images; width and height (0: not known) are checked against the depth image when given.")
        .def(py::init([](double fx, double fy, double cx, double cy, int width, int height) {
                 Camera c{fx, fy, cx, cy, width, height};
                 validate(c);
                 return c;
             }),
             "fx"_a, "fy"_a, "cx"_a, "cy"_a, "width"_a = 0, "height"_a = 0)
        .def_readonly("fx", &Camera::fx)
        .def_readonly("fy", &Camera::fy)
        .def_readonly("cx", &Camera::cx)
        .def_readonly("cy", &Camera::cy)
        .def_readonly("width", &Camera::width, "image columns, 0 when not known")
        .def_readonly("height", &Camera::height, "image rows, 0 when not known")
        .def("backproject", &Camera::backproject, "u"_a, "v"_a, "z"_a,
             "The camera-frame point at pixel (u, v), depth z.")
        .def(
            "resized", [](const Camera& c, int width, int height) { return resized(c, width, height); }, "width"_a,
            "height"_a,
            "The intrinsics for this camera's image resampled to width x height (cv2.resize, a decimation filter): "
            "focal lengths and principal point scaled about pixel corners. Needs the camera's own width and height.")
        .def_static(
            "from_matrix",
            [](const py::object& K, int width, int height) {
                Json j = {{"K", json_of(K)}};
                if (width != 0 || height != 0) {
                    j["width"] = width;
                    j["height"] = height;
                }
                return camera_from_json(j, CameraForm::camera_info);
            },
            "K"_a, "width"_a = 0, "height"_a = 0,
            "From a 3x3 intrinsic matrix [[fx, 0, cx], [0, fy, cy], [0, 0, 1]] (a nested list or an array).")
        .def_static(
            "from_camera_info",
            [](const py::object& info) {
                return camera_from_json(
                    camera_fields(info, {"K", "k", "D", "d", "distortion_model", "width", "height"}),
                    CameraForm::camera_info);
            },
            "info"_a,
            "From a ROS sensor_msgs/CameraInfo (ROS 1's K and D, ROS 2's k and d), a message object or its dict: "
            "K (9 numbers, row by row), width, height. Its distortion must be zero: undistort first.")
        .def_static(
            "from_open3d",
            [](const py::object& intrinsic) {
                return camera_from_json(camera_fields(intrinsic, {"intrinsic_matrix", "width", "height"}),
                                        CameraForm::open3d);
            },
            "intrinsic"_a,
            "From an open3d.camera.PinholeCameraIntrinsic (intrinsic_matrix 3x3, width, height), or its JSON "
            "(text or dict: intrinsic_matrix as 9 numbers column by column, as Open3D writes it).")
        .def_static(
            "from_realsense",
            [](const py::object& intrinsics) {
                return camera_from_json(
                    camera_fields(intrinsics, {"fx", "fy", "ppx", "ppy", "width", "height", "model", "coeffs"}),
                    CameraForm::realsense);
            },
            "intrinsics"_a,
            "From pyrealsense2 intrinsics (fx, fy, ppx, ppy, width, height, model, coeffs), duck-typed. Non-zero "
            "distortion coefficients are an error: undistort (or align to an undistorted stream) first.")
        .def_static(
            "from_json", [](const std::string& text) { return camera_from_json(parse_text(text, "camera")); }, "text"_a,
            "From JSON text in any form graspfind_cli --camera reads.")
        .def(
            "to_json", [](const Camera& c) { return to_json(c).dump(2); }, "fx, fy, cx, cy (and width, height).")
        .def(py::pickle(
            [](const Camera& c) { return py::make_tuple(kPickleVersion, c.fx, c.fy, c.cx, c.cy, c.width, c.height); },
            [](const py::tuple& t) {
                check_state<7>(t, "Camera");
                Camera c{t[1].cast<double>(), t[2].cast<double>(), t[3].cast<double>(),
                         t[4].cast<double>(), t[5].cast<int>(),    t[6].cast<int>()};
                validate(c);
                return c;
            }))
        .def("__repr__", [](const Camera& c) {
            std::ostringstream s;
            s << "Camera(fx=" << c.fx << ", fy=" << c.fy << ", cx=" << c.cx << ", cy=" << c.cy;
            if (c.width > 0) s << ", width=" << c.width << ", height=" << c.height;
            s << ")";
            return s.str();
        });

    py::enum_<ObjectTest>(m, "ObjectTest", "How the search decides that a pair's midpoint lies on an object.")
        .value("color", ObjectTest::color)
        .value("foreground", ObjectTest::foreground);

    py::class_<Config> config(m, "Config", "Every parameter of the pipeline; defaults are the report's values.");
    config
        .def(py::init(&config_of_fields),
             "Config(**fields): the defaults, with any field set by its name (an unknown name is a ValueError); "
             "validated.")
        .def_readwrite("edge_threshold", &Config::edge_threshold, "min gradient magnitude, metres per pixel")
        .def_readwrite("antipodal_tolerance", &Config::antipodal_tolerance, "rad; partner direction within this of pi")
        .def_readwrite("friction_coef", &Config::friction_coef, "contact normals inside the cone atan(friction_coef)")
        .def_readwrite("max_opening_m", &Config::max_opening_m)
        .def_readwrite("min_width_m", &Config::min_width_m)
        .def_readwrite("max_opening_px", &Config::max_opening_px, "without a camera")
        .def_readwrite("min_width_px", &Config::min_width_px, "without a camera")
        .def_readwrite("flatness_tolerance_m", &Config::flatness_tolerance_m)
        .def_readwrite("contact_length_m", &Config::contact_length_m)
        .def_readwrite("contact_length_px", &Config::contact_length_px, "without a camera")
        .def_readwrite("max_surface_slope", &Config::max_surface_slope,
                       "rad; with a camera, grasped surfaces within this of the table")
        .def_readwrite("object_test", &Config::object_test)
        .def_property(
            "object_hues",
            [](const Config& c) {
                py::list out;
                for (const HueRange& h : c.object_hues) out.append(py::make_tuple(h.lo_deg, h.hi_deg));
                return out;
            },
            [](Config& c, const std::vector<std::pair<double, double>>& hues) {
                c.object_hues.clear();
                for (const auto& [lo, hi] : hues) c.object_hues.push_back({lo, hi});
            },
            "list of (lo_deg, hi_deg) hue ranges; lo > hi wraps through 0")
        .def_readwrite("min_saturation", &Config::min_saturation)
        .def_readwrite("min_value", &Config::min_value)
        .def_readwrite("foreground_min_height_m", &Config::foreground_min_height_m)
        .def_readwrite("similarity_radius_m", &Config::similarity_radius_m)
        .def_readwrite("similarity_radius_px", &Config::similarity_radius_px, "without a camera")
        .def_readwrite("similarity_angle_tolerance", &Config::similarity_angle_tolerance)
        .def_readwrite("similarity_width_tolerance_m", &Config::similarity_width_tolerance_m)
        .def_readwrite("similarity_width_tolerance_px", &Config::similarity_width_tolerance_px, "without a camera")
        .def_readwrite("range_weight", &Config::range_weight)
        .def_readwrite("grasps_per_object", &Config::grasps_per_object)
        .def_readwrite("min_object_area_px", &Config::min_object_area_px)
        .def_readwrite("max_object_size_m", &Config::max_object_size_m, "larger regions are fixtures (bin walls)")
        .def_readwrite("max_object_size_px", &Config::max_object_size_px, "without a camera")
        .def_readwrite("container_wall_m", &Config::container_wall_m,
                       "how far in from a container's outer edge its walls and rim reach (floor plan)")
        .def_readwrite("max_pixels", &Config::max_pixels, "pixel budget of a frame; more is a ValueError")
        .def_readwrite("finger_pad_width_m", &Config::finger_pad_width_m, "the pad's extent across the closing line")
        .def_readwrite("finger_thickness_m", &Config::finger_thickness_m, "a finger's extent along the closing line")
        .def_readwrite("finger_depth_m", &Config::finger_depth_m, "fingertips close this far below the contacts")
        .def_readwrite("finger_length_m", &Config::finger_length_m,
                       "a finger's length, tip to palm: the clearance test reads its path this high above the tips")
        .def_readwrite("palm_width_m", &Config::palm_width_m,
                       "the palm's extent along the closing line, above the fingers; 0: no palm")
        .def_readwrite("approach_distance_m", &Config::approach_distance_m,
                       "how far back along the approach the gripper starts: the palm's path is read from there")
        .def_readwrite("min_closing_depth_m", &Config::min_closing_depth_m,
                       "fingers stopped higher than this below the contacts fail clearance")
        .def_readwrite("clearance_margin_m", &Config::clearance_margin_m, "each pad opens this far outside its contact")
        .def_readwrite("lateral_margin_m", &Config::lateral_margin_m,
                       "each pad's footprint grows by at least this across the closing line")
        .def_readwrite("finger_pad_width_px", &Config::finger_pad_width_px, "without a camera")
        .def_readwrite("finger_thickness_px", &Config::finger_thickness_px, "without a camera")
        .def_readwrite("clearance_margin_px", &Config::clearance_margin_px, "without a camera")
        .def_readwrite("require_clearance", &Config::require_clearance,
                       "drop candidates whose fingers do not fit, before scoring")
        .def(
            "validate", [](const Config& c) { validate(c); }, "Raises ValueError naming the first bad field.")
        .def(
            "to_json", [](const Config& c) { return to_json(c).dump(2); },
            "Every field by its name, as graspfind_cli --config reads it.")
        .def_static(
            "from_json", [](const std::string& text) { return config_from_json(parse_text(text, "config")); }, "text"_a,
            "A Config from JSON text; keys not given keep the defaults, unknown keys are an error.")
        .def(py::pickle([](const Config& c) { return py::make_tuple(kPickleVersion, to_json(c).dump()); },
                        [](const py::tuple& t) {
                            check_state<2>(t, "Config");
                            return config_from_json(Json::parse(t[1].cast<std::string>()));
                        }))
        .def("__repr__", [](const Config& c) {
            std::ostringstream s;
            s << "Config(edge_threshold=" << c.edge_threshold << ", antipodal_tolerance=" << c.antipodal_tolerance
              << ", friction_coef=" << c.friction_coef << ", max_opening_m=" << c.max_opening_m << ", ...)";
            return s.str();
        });

    py::class_<Gradient>(m, "Gradient", "The depth gradient's planes, metres per pixel (right and up positive).")
        .def_property_readonly("gx", [](const Gradient& g) { return to_numpy(g.gx); })
        .def_property_readonly("gy", [](const Gradient& g) { return to_numpy(g.gy); })
        .def_property_readonly("magnitude", [](const Gradient& g) { return to_numpy(g.magnitude); })
        .def_property_readonly("direction", [](const Gradient& g) { return to_numpy(g.direction); });

    py::class_<Candidate> candidate(m, "Candidate", "A pair of antipodal contacts from the search.");
    bind_candidate_fields(candidate);
    candidate.def(py::pickle(&candidate_state, &candidate_of_state)).def("__repr__", [](const Candidate& c) {
        return repr_candidate("Candidate", c, "");
    });

    py::class_<Score>(m, "Score", "A candidate's similarity count and the report's ranges.")
        .def_readonly("support", &Score::support)
        .def_readonly("balance_px", &Score::balance_px)
        .def_readonly("score", &Score::score)
        .def("__repr__", [](const Score& s) {
            return "Score(support=" + std::to_string(s.support) + ", score=" + std::to_string(s.score) + ")";
        });

    py::class_<Similarity>(m, "Similarity", "Pixel tolerances of the similarity test.")
        .def_readonly("radius_px", &Similarity::radius_px)
        .def_readonly("angle_tolerance", &Similarity::angle_tolerance)
        .def_readonly("width_tolerance_px", &Similarity::width_tolerance_px)
        .def_readonly("range_weight", &Similarity::range_weight)
        .def_readonly("alternate_radius_px", &Similarity::alternate_radius_px,
                      "alternates listed where too few grasps are apart lie farther than this from every grasp "
                      "listed (a finger pad's width)");

    py::class_<Grasp, Candidate> grasp(
        m, "Grasp",
        "A selected grasp: a Candidate with its score, support and quality; with a camera also width_m and the pose "
        "(4x4, camera frame) with its position and quaternion; with camera_pose also the same in the world.");
    grasp
        .def_readonly("score", &Grasp::score,
                      "support + range_weight * balance_px / radius_px: ranks the grasps of one frame (its scale "
                      "grows with the image size of the object)")
        .def_readonly("support", &Grasp::support, "how many other candidates are similar to it")
        .def_readonly("quality", &Grasp::quality,
                      "in [0, 1]: support over the most a candidate can have at this similarity radius, comparable "
                      "across frames, distances and resolutions")
        .def_readonly("width_m", &Grasp::width_m, "3-D distance between the contacts, or None without a camera")
        .def_readonly("pose", &Grasp::pose,
                      "4x4 pose in the camera frame (origin at the centre, z approach, x closing), or None")
        .def_property_readonly(
            "position", [](const Grasp& g) { return position_of(g.pose); }, "pose's origin (x, y, z), or None")
        .def_property_readonly(
            "quaternion", [](const Grasp& g) { return quaternion_of(g.pose); },
            "pose's rotation as a unit quaternion (x, y, z, w), ROS's order, w >= 0; or None")
        .def_readonly("pose_world", &Grasp::pose_world, "camera_pose @ pose when find_grasp had camera_pose, or None")
        .def_property_readonly(
            "position_world", [](const Grasp& g) { return position_of(g.pose_world); }, "pose_world's origin, or None")
        .def_property_readonly(
            "quaternion_world", [](const Grasp& g) { return quaternion_of(g.pose_world); },
            "pose_world's rotation (x, y, z, w), or None")
        .def(py::pickle(&grasp_state, &grasp_of_state))
        .def("__repr__",
             [](const Grasp& g) { return repr_candidate("Grasp", g, ", score=" + std::to_string(g.score)); });

    m.def(
        "depth_gradient",
        [](const py::array& depth) {
            const DepthView view = depth_view(depth);
            py::gil_scoped_release release;
            return depth_gradient(view);
        },
        "depth"_a, doc("Stage 1: central differences with the report's signs.", {kDepthDoc}).c_str());

    m.def(
        "find_candidates",
        [](const py::array& depth, const py::object& rgb, const std::optional<Camera>& camera,
           const std::optional<Config>& config, const std::optional<double>& depth_scale) {
            const Config cfg = config_or_default(config);
            MetricDepth d = metric_depth(depth, depth_scale, cfg);
            const RgbView c = rgb_view(rgb);
            py::gil_scoped_release release;
            d.convert();
            return find_candidates(d.view, c, camera, cfg);
        },
        "depth"_a, "rgb"_a = py::none(), "camera"_a = py::none(), "config"_a = py::none(), "depth_scale"_a = py::none(),
        doc("Stage 2: antipodal contact pairs.", {kMetricDepthDoc, kRgbDoc, kCameraDoc, kConfigDoc, kDepthScaleDoc})
            .c_str());

    m.def(
        "similarity_for",
        [](const std::vector<Candidate>& candidates, const std::optional<Camera>& camera,
           const std::optional<Config>& config) {
            return similarity_for(candidates, camera, config_or_default(config));
        },
        "candidates"_a, "camera"_a = py::none(), "config"_a = py::none(),
        doc("The pixel tolerances used to score these candidates.", {kCameraDoc, kConfigDoc}).c_str());

    // The hash and the brute-force reference share one signature and must give equal scores.
    using Scorer = std::vector<Score> (*)(const std::vector<Candidate>&, const Similarity&);
    const auto bind_scorer = [&m](const char* name, Scorer scorer, const char* what) {
        m.def(
            name,
            [scorer](const std::vector<Candidate>& candidates, const std::optional<Camera>& camera,
                     const std::optional<Config>& config) {
                const Similarity s = similarity_for(candidates, camera, config_or_default(config));
                py::gil_scoped_release release;
                return scorer(candidates, s);
            },
            "candidates"_a, "camera"_a = py::none(), "config"_a = py::none(),
            doc(what, {kCameraDoc, kConfigDoc}).c_str());
    };
    bind_scorer("score_candidates", &score_candidates, "Stage 3: similarity counts on a spatial hash.");
    bind_scorer("score_candidates_brute_force", &score_candidates_brute_force,
                "Stage 3 by comparing every pair, the report's O(n^2) reference.");

    m.def(
        "select_best",
        [](const std::vector<Candidate>& candidates, const std::vector<Score>& scores,
           const std::optional<Camera>& camera, const std::optional<Config>& config, int n_best) {
            const Config cfg = config_or_default(config);
            const Similarity s = similarity_for(candidates, camera, cfg);
            py::gil_scoped_release release;
            return select_best(candidates, scores, s, cfg.grasps_per_object, n_best);
        },
        "candidates"_a, "scores"_a, "camera"_a = py::none(), "config"_a = py::none(), "n_best"_a = 6,
        doc("Stage 4: the best per object, then by score, then alternates beside them where too few are apart "
            "(Similarity.alternate_radius_px).",
            {kCameraDoc, kConfigDoc, kNBestDoc})
            .c_str());

    m.def(
        "find_grasp",
        [](const py::array& depth, const py::object& rgb, const std::optional<Camera>& camera,
           const std::optional<Config>& config, int n_best, const py::object& camera_pose,
           const std::optional<double>& depth_scale) {
            return find_grasp_checked(depth, rgb, camera, config, n_best, camera_pose, depth_scale, nullptr);
        },
        "depth"_a, "rgb"_a = py::none(), "camera"_a = py::none(), "config"_a = py::none(), "n_best"_a = 6,
        "camera_pose"_a = py::none(), "depth_scale"_a = py::none(),
        doc("The n_best best grasps, best first.",
            {kMetricDepthDoc, kRgbDoc, kCameraDoc, kConfigDoc, kNBestDoc, kCameraPoseDoc, kDepthScaleDoc})
            .c_str());

    m.def(
        "find_grasp_batch",
        [](const py::object& depths, const py::object& rgbs, const py::object& camera,
           const std::optional<Config>& config, int n_best, const py::object& camera_pose,
           const std::optional<double>& depth_scale, int threads) {
            check_threads(threads);
            const Config cfg = config_or_default(config);
            const std::vector<py::object> depth_items = items_of(depths, "depths", 2);
            const std::size_t n = depth_items.size();
            std::vector<py::object> rgb_items(n, py::none());
            if (!rgbs.is_none()) rgb_items = items_of(rgbs, "rgbs", 3);
            if (rgb_items.size() != n) {
                throw py::value_error("rgbs: " + std::to_string(rgb_items.size()) + " images for " + std::to_string(n) +
                                      " depths (give one per frame, None where a frame has none)");
            }
            const auto cameras = per_frame<Camera>(
                camera, n, "camera", [](const py::object& o) { return py::isinstance<Camera>(o); },
                [](const py::object& o, const std::string& name) {
                    if (!py::isinstance<Camera>(o)) throw py::value_error(name + ": expected a Camera or None");
                    return o.cast<Camera>();
                });
            const auto poses = per_frame<Eigen::Matrix4d>(
                camera_pose, n, "camera_pose", &is_one_pose,
                [](const py::object& o, const std::string& name) { return matrix4_of(o, name.c_str()); });
            // The views and conversions, built while the GIL is held; the arrays outlive them.
            std::vector<MetricDepth> metric(n);
            std::vector<BatchFrame> frames(n);
            for (std::size_t i = 0; i < n; ++i) {
                check_frame(i, [&] {
                    if (!py::isinstance<py::array>(depth_items[i])) {
                        throw py::value_error("depth: expected a numpy array, got " +
                                              py::str(py::type::of(depth_items[i])).cast<std::string>());
                    }
                    metric[i] = metric_depth(depth_items[i].cast<py::array>(), depth_scale, cfg);
                    frames[i].rgb = rgb_view(rgb_items[i]);
                });
                frames[i].camera = cameras[i];
                frames[i].camera_pose = poses[i];
            }
            std::vector<std::vector<Grasp>> results;
            {
                py::gil_scoped_release release;  // only core work inside: no py:: objects
                for_each_frame(n, threads, [&](std::size_t i, Workspace&) { metric[i].convert(); });
                for (std::size_t i = 0; i < n; ++i) frames[i].depth = metric[i].view;
                results = find_grasp_batch(frames, cfg, n_best, threads);
            }
            return results;
        },
        "depths"_a, "rgbs"_a = py::none(), "camera"_a = py::none(), "config"_a = py::none(), "n_best"_a = 6,
        "camera_pose"_a = py::none(), "depth_scale"_a = py::none(), "threads"_a = 1,
        doc("find_grasp on many frames on `threads` threads (each with its own workspace, the GIL released): "
            "a list with find_grasp's result for each frame, in input order, each exactly what find_grasp gives. "
            "Every frame is checked before any is searched; a bad one raises ValueError starting 'frame I: '.",
            {"depths: a sequence of depth arrays (frames may differ in size), or an (N, H, W) array; each as for "
             "find_grasp's depth.",
             "rgbs: None, or one rgb (or None) per frame: a sequence or an (N, H, W, 3) uint8 array.",
             "camera: a Camera (or None) for every frame, or a sequence of one Camera (or None) per frame.", kConfigDoc,
             kNBestDoc,
             "camera_pose: None, one 4x4 pose for every frame, or a sequence of one (or None) per frame; as for "
             "find_grasp.",
             "depth_scale: as for find_grasp, one scale for every uint16 frame.",
             "threads: how many threads, 1 to 256 (the calling thread is one of them)."})
            .c_str());

    m.def(
        "grasps_to_json",
        [](const std::vector<Grasp>& grasps, int rows, int cols, const std::optional<Camera>& camera,
           const py::object& camera_pose, const py::object& source) {
            std::optional<Eigen::Matrix4d> to_world;
            if (!camera_pose.is_none()) to_world = matrix4_of(camera_pose, "camera_pose");
            return grasps_document(grasps, rows, cols, camera, to_world,
                                   source.is_none() ? Json::object() : json_of(source))
                .dump(2);
        },
        "grasps"_a, "rows"_a, "cols"_a, "camera"_a = py::none(), "camera_pose"_a = py::none(), "source"_a = py::none(),
        "The grasps as the versioned JSON document graspfind_cli writes (README 'Grasps as JSON'); source: a dict "
        "saying where the frame came from.");

    m.def(
        "draw_grasps",
        [](const py::array& image, const std::vector<Candidate>& grasps, bool numbered) {
            const cv::Mat in = image_of(image);
            cv::Mat out;
            {
                py::gil_scoped_release release;
                out = draw_grasps(in, grasps, numbered);
            }
            return numpy_of(out);
        },
        "image"_a, "grasps"_a, "numbered"_a = true,
        "The grasps (or candidates) drawn over a copy of image ((H, W, 3) RGB or (H, W) grey, uint8), as "
        "graspfind_cli --overlay draws them: red jaws over a white halo, a thin line between the contacts, a green "
        "centre, and with numbered each one's rank (1 first). Returns (H, W, 3) uint8 RGB.");

    m.def(
        "text_panel",
        [](const std::vector<std::string>& lines, int width) { return numpy_of(text_panel(lines, width)); }, "lines"_a,
        "width"_a,
        "The lines of text, black on white, wrapped at words to a picture width pixels wide (64 to 16384), as tall "
        "as they need. Returns (H, width, 3) uint8 RGB.");

    m.def(
        "depth_picture",
        [](const py::array& depth) {
            const DepthView view = depth_view(depth);
            DepthImage owned;
            owned.data = cv::Mat(view.rows, view.cols, view.type == DepthType::float32 ? CV_32FC1 : CV_64FC1);
            for (int r = 0; r < view.rows; ++r) {
                for (int c = 0; c < view.cols; ++c) {
                    if (view.type == DepthType::float32) {
                        owned.data.at<float>(r, c) = static_cast<float>(view.at(r, c));
                    } else {
                        owned.data.at<double>(r, c) = view.at(r, c);
                    }
                }
            }
            return numpy_of(depth_picture(owned));
        },
        "depth"_a,
        doc("A grey (H, W, 3) uint8 picture of the depth, near bright, no reading black: graspfind_cli's overlay "
            "background without RGB.",
            {kDepthDoc})
            .c_str());

    m.def(
        "quaternion_xyzw", [](const Eigen::Matrix3d& rotation) { return quaternion_xyzw(rotation); }, "rotation"_a,
        "The unit quaternion (x, y, z, w), ROS's and pybullet's order, w >= 0, of a 3x3 rotation matrix; exact at "
        "half turns (top-down grasps), where the naive formula's signs are rounding noise.");

    bind_explanation(m);
    m.def(
        "find_grasp_explained",
        [](const py::array& depth, const py::object& rgb, const std::optional<Camera>& camera,
           const std::optional<Config>& config, int n_best, const py::object& camera_pose,
           const std::optional<double>& depth_scale) {
            Explanation explanation;
            auto grasps =
                find_grasp_checked(depth, rgb, camera, config, n_best, camera_pose, depth_scale, &explanation);
            return py::make_tuple(std::move(grasps), explanation);
        },
        "depth"_a, "rgb"_a = py::none(), "camera"_a = py::none(), "config"_a = py::none(), "n_best"_a = 6,
        "camera_pose"_a = py::none(), "depth_scale"_a = py::none(),
        doc("(grasps, explanation): find_grasp's grasps and an Explanation of each stage's counts, the "
            "search's rejections by test and the estimated noise (print it to read it).",
            {kMetricDepthDoc, kRgbDoc, kCameraDoc, kConfigDoc, kNBestDoc, kCameraPoseDoc, kDepthScaleDoc})
            .c_str());

    m.def(
        "grasps_to_array", [](const std::vector<Grasp>& grasps) { return grasps_to_array(grasps); }, "grasps"_a,
        "An (N, len(GRASP_ARRAY_COLUMNS)) float64 array, one row per grasp; the columns are GRASP_ARRAY_COLUMNS "
        "(NaN where a grasp has no width_m or pose).");
    py::tuple columns(grasp_array_columns().size());
    for (std::size_t i = 0; i < grasp_array_columns().size(); ++i) columns[i] = grasp_array_columns()[i];
    m.attr("GRASP_ARRAY_COLUMNS") = columns;
}
