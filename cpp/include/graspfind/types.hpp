// The types every stage shares: image views over caller-owned buffers, the camera, the
// configuration with the report's values as defaults, and the candidate and grasp records.
//
// Conventions (see README "Conventions"):
//   pixels   (u, v): u the column (right), v the row (down); a pixel's centre is at integers.
//   camera   OpenCV axes: x right, y down, z forward along the optical axis; metres.
//   angle    in [0, pi), the report's convention angle = (pi/2 - atan2(dy, dx)) mod pi for a
//            closing direction (dx, dy) with y up; in pixel coordinates the jaws close along
//            (sin(angle), -cos(angle)). 0: jaws close vertically on screen.
#pragma once

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace graspfind {

enum class DepthType { float32, float64 };

// A non-owning view of a depth image in metres, rows and columns at any byte strides, so a
// numpy array (C order, Fortran order or a slice) is read without a copy. Values that are 0,
// NaN, inf or negative mean "no reading".
struct DepthView {
    const void* data = nullptr;
    int rows = 0;
    int cols = 0;
    std::ptrdiff_t row_stride = 0;  //!< bytes between rows
    std::ptrdiff_t col_stride = 0;  //!< bytes between columns
    DepthType type = DepthType::float32;

    double at(int row, int col) const {
        const auto* p = static_cast<const unsigned char*>(data) + row * row_stride + col * col_stride;
        return type == DepthType::float32 ? static_cast<double>(*reinterpret_cast<const float*>(p))
                                          : *reinterpret_cast<const double*>(p);
    }
    bool empty() const { return rows == 0 || cols == 0; }
    //! Whether rows are arrays of the element type, suitably aligned, so they can be read through pointers.
    bool rows_contiguous() const {
        const std::ptrdiff_t size = type == DepthType::float32 ? 4 : 8;
        const auto address = reinterpret_cast<std::uintptr_t>(data);
        return col_stride == size && row_stride % size == 0 && address % static_cast<std::uintptr_t>(size) == 0;
    }
    //! Row r as an array of T: only where rows_contiguous() and T is the element type.
    template <typename T>
    const T* row(int r) const {
        return reinterpret_cast<const T*>(static_cast<const unsigned char*>(data) + r * row_stride);
    }
};

// Views over contiguous C-order buffers, for C++ callers and tests.
DepthView view_of(const std::vector<float>& depth, int rows, int cols);
DepthView view_of(const std::vector<double>& depth, int rows, int cols);

// A non-owning view of an RGB image, 8 bits a channel, channels in R, G, B order.
struct RgbView {
    const std::uint8_t* data = nullptr;
    int rows = 0;
    int cols = 0;
    std::ptrdiff_t row_stride = 0;      //!< bytes between rows
    std::ptrdiff_t col_stride = 0;      //!< bytes between columns
    std::ptrdiff_t channel_stride = 1;  //!< bytes between R, G and B

    std::uint8_t at(int row, int col, int channel) const {
        return data[row * row_stride + col * col_stride + channel * channel_stride];
    }
    bool empty() const { return data == nullptr || rows == 0 || cols == 0; }
};

RgbView view_of(const std::vector<std::uint8_t>& rgb, int rows, int cols);

// Pinhole intrinsics in pixels, OpenCV axes. Without distortion: the caller undistorts.
struct Camera {
    double fx = 0.0;
    double fy = 0.0;
    double cx = 0.0;
    double cy = 0.0;
    int width = 0;   //!< image columns the intrinsics belong to; 0: not known (then not checked)
    int height = 0;  //!< image rows; 0 with width

    //! The camera-frame point seen at pixel (u, v) with z-depth z (metres).
    Eigen::Vector3d backproject(double u, double v, double z) const {
        return {(u - cx) * z / fx, (v - cy) * z / fy, z};
    }
};
void validate(const Camera& camera);  // throws std::invalid_argument naming the field

// The intrinsics of the same camera's image resampled to width x height (cv::resize, a sensor's
// decimation filter, a stream at another resolution): the focal lengths scale with the image, and
// the principal point with it about pixel corners, not centres (pixel u's centre is at
// (u + 0.5) s - 0.5 in the new image). Needs the size the intrinsics belong to (camera.width and
// height): std::invalid_argument naming what is missing or not positive.
Camera resized(const Camera& camera, int width, int height);

// A hue interval in degrees [0, 360); lo > hi wraps through 0 (red).
struct HueRange {
    double lo_deg = 0.0;
    double hi_deg = 0.0;
};

// How the search decides that a pair's midpoint lies on an object. An RGB image never chooses
// the test: objects come in every colour, so the default is foreground, and the report's hue
// test is asked for by name (the UR5 demo does, as the report did).
enum class ObjectTest {
    color,       //!< the report's test: hue in object_hues, saturated and bright enough
    foreground,  //!< depth at least foreground_min_height_m in front of the supporting plane
};

// Every parameter of the pipeline, the report's values as defaults. Pixel-valued fields are the
// fallbacks used without a camera; with a camera the metric fields are converted per candidate
// at its own depth (width_px = width_m * fx / z).
struct Config {
    // search
    //! min gradient magnitude, metres per pixel. A one-pixel step of height h gives h / 2 here, so
    //! 0.0075 sees every step as tall as the fingers reach below the contacts (finger_depth_m,
    //! 15 mm). The report's 0.015 saw only steps of 30 mm: an object lower than 3 cm (a lying
    //! can, a flat toy) had no edge at all.
    double edge_threshold = 0.0075;
    double antipodal_tolerance = 0.2;     //!< rad; partner direction within this of pi (report)
    double friction_coef = 0.5;           //!< Coulomb friction; contact normals inside the cone
    double max_opening_m = 0.10;          //!< gripper's maximum opening (report: 10 cm)
    double min_width_m = 0.005;           //!< narrower spans are noise, not objects
    double max_opening_px = 90.0;         //!< without a camera (the report's qhigh value)
    double min_width_px = 4.0;            //!< without a camera
    double flatness_tolerance_m = 0.004;  //!< surface between contacts within this of a plane
    // A pad's contact patch along the edge, over which the normals must lie in the friction cone:
    // what a rubber pad pressed on a curved surface touches, not its whole width. It bounds the
    // edge's radius from below at (contact_length_m / 2) / atan(friction_coef), 8.6 mm by
    // default: cans, mugs and the rounded parts of irregular objects pass, corners do not.
    double contact_length_m = 0.008;
    double contact_length_px = 8.0;  //!< without a camera (about 0.008 m at max_opening_px's scale)
    // rad; with a camera, the surfaces grasped across lie within this of the table: tops, not sides.
    // 45 degrees, where side_graspable's views split them too (search.cpp); at 0.5 (28.6 degrees)
    // a bowl's rim leaning 30 degrees was a side wherever a pixel is finer than 1 mm (qlow).
    double max_surface_slope = 0.78539816339744831;  // pi / 4
    ObjectTest object_test = ObjectTest::foreground;
    std::vector<HueRange> object_hues = {{345.0, 15.0}, {15.0, 40.0}, {40.0, 70.0}};  //!< red, orange, yellow
    double min_saturation = 0.35;           //!< HSV saturation in [0, 1] of an object's colour
    double min_value = 0.15;                //!< HSV value in [0, 1] of an object's colour
    double foreground_min_height_m = 0.01;  //!< in front of the supporting plane, metres of depth
    // score
    double similarity_radius_m = 0.05;        //!< centres closer than this are similar
    double similarity_radius_px = 46.0;       //!< without a camera
    double similarity_angle_tolerance = 0.2;  //!< rad, angles compared mod pi
    double similarity_width_tolerance_m = 0.01;
    double similarity_width_tolerance_px = 9.0;  //!< without a camera
    double range_weight = 1.0;                   //!< weight of the report's "ranges" term (central grasps win)
    // select
    int grasps_per_object = 2;    //!< the report takes the two best grasps of every object
    int min_object_area_px = 30;  //!< smaller connected regions are not objects
    // A region larger than this across (its bounding box's diagonal) is a fixture, not an object:
    // a bin's walls, a shelf, a table's edge. The largest object the user picks; by default four
    // of the gripper's openings, which holds a cereal box standing (30 cm across, 21 cm tall)
    // and not a tote's rim (40-60 cm).
    double max_object_size_m = 0.4;
    double max_object_size_px = 360.0;  //!< without a camera (4 x max_opening_px)
    // How far in from a container's outer edge its walls and rim reach, on its floor plan: the
    // wall's thickness with its lip. What stands further in is the container's contents, even
    // where it leans on a wall (objects.hpp). Plastic totes and bins: walls of 3-10 mm.
    double container_wall_m = 0.02;
    // limits
    int max_pixels =
        50'000'000;  //!< pixel budget of a frame (and of a file's declared size): covers every depth camera
    // gripper (max_opening_m above is its maximum opening): see clearance.hpp
    double finger_pad_width_m = 0.02;   //!< the pad's extent across the closing line
    double finger_thickness_m = 0.012;  //!< a finger's extent along the closing line (pad and stem)
    double finger_depth_m = 0.015;      //!< how far below the contacts the fingertips close
    //! A finger's length, tip to palm: the path the clearance test reads runs this high above the tips.
    double finger_length_m = 0.06;
    //! The palm's extent along the closing line, above the fingers (the fingers' span at the
    //! maximum opening: 0.10 + 2 x 0.012); 0: no palm. The clearance test reads its path too.
    double palm_width_m = 0.124;
    //! How far back along its approach the gripper starts (its pre-grasp pose): the palm's path
    //! the clearance test reads runs from there down to where the palm stops.
    double approach_distance_m = 0.10;
    //! Fingers stopped by something higher than this below the contacts cannot hold: clearance fails.
    double min_closing_depth_m = 0.005;
    //! each pad opens this far outside its contact before descending (up to twice as far: clearance.hpp)
    double clearance_margin_m = 0.005;
    //! each pad's footprint grows by at least this across the closing line (and by a pixel's pitch)
    double lateral_margin_m = 0.002;
    double finger_pad_width_px = 14.0;  //!< without a camera (0.02 m at the report's qhigh scale)
    double finger_thickness_px = 8.0;   //!< without a camera
    double clearance_margin_px = 4.0;   //!< without a camera
    bool require_clearance = false;     //!< drop candidates whose fingers do not fit, before scoring (README)
};
void validate(const Config& config);  // throws std::invalid_argument naming the field

// A pair of antipodal contacts found by the search.
struct Candidate {
    Eigen::Vector2d center = Eigen::Vector2d::Zero();  //!< (u, v) pixels, midpoint of p1 and p2
    double angle = 0.0;                                //!< rad in [0, pi), see the convention above
    double width_px = 0.0;                             //!< pixel distance between the contacts
    Eigen::Vector2i p1 = Eigen::Vector2i::Zero();      //!< first contact (u, v)
    Eigen::Vector2i p2 = Eigen::Vector2i::Zero();      //!< second contact (u, v)
    double depth = 0.0;                                //!< metres at the centre
    //! The object region the centre lies on: 1, 2, ... in raster order of the regions' first pixels.
    int object_id = 0;
    // Set by the clearance stage (clearance.hpp); find_candidates leaves the defaults.
    std::optional<double> pre_grasp_opening_m;  //!< the jaws' opening before they descend (with a camera)
    double pre_grasp_opening_px = 0.0;          //!< the same in pixels
    double closing_depth_m = 0.0;               //!< how far below the contacts the fingertips get (<= finger_depth_m)
    bool clearance_passed = false;              //!< both fingers reach finger_depth_m unobstructed
    //! The approach (camera frame, unit) the clearance stage tested the fingers along: the surface's
    //! normal between the contacts, or the support's side where they fit better so (clearance.hpp).
    //! attach_pose uses it; none before the stage, or where it built no grasp frame.
    std::optional<Eigen::Vector3d> approach;
};

// The similarity of one candidate to all others (score stage).
struct Score {
    int support = 0;          //!< how many other candidates are similar to it
    double balance_px = 0.0;  //!< how far similar grasps reach on its less-covered side
    double score = 0.0;       //!< support + range_weight * balance_px / radius_px
};

// A selected grasp: the candidate, its score and, with a camera, its metric size and pose.
struct Grasp : Candidate {
    double score = 0.0;             //!< support + range_weight * balance (score.hpp): ranks grasps within one frame
    int support = 0;                //!< how many other candidates are similar to it
    double quality = 0.0;           //!< in [0, 1], support over the most a grasp can have (select.hpp): across frames
    std::optional<double> width_m;  //!< 3-D distance between the contacts
    std::optional<Eigen::Matrix4d> pose;        //!< camera frame: origin at the centre, z approach, x closing
    std::optional<Eigen::Matrix4d> pose_world;  //!< the same in the world, when the camera's pose is given
};

}  // namespace graspfind
