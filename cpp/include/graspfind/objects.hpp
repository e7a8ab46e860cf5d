// Which pixels belong to objects, and which object: the report's colour test (an orange, red
// or yellow midpoint) and, for objects of any colour, a test against the supporting plane.
#pragma once

#include "graspfind/color.hpp"
#include "graspfind/depth.hpp"
#include "graspfind/support_plane.hpp"
#include "graspfind/types.hpp"

#include <opencv2/core.hpp>

#include <array>
#include <cmath>
#include <cstdint>
#include <optional>
#include <vector>

namespace graspfind {

// The object mask's test: the colour test on the RGB image or, for objects of any colour, the
// foreground test (a valid depth at least foreground_min_height_m in front of the supporting
// plane; nothing when no plane was found), as resolved_object_test decides. ObjectRegions asks
// it. The images, config and plane must outlive it.
class ObjectMask {
public:
    // `support`: support_plane_for's plane, read by the foreground test only. `color`: a
    // ColorTest for this config kept by the caller (it must outlive the mask), or none: the mask
    // builds its own when it needs one.
    ObjectMask(const DepthView& depth, const RgbView& rgb, const Config& config, const SupportPlane& support,
               const ColorTest* color = nullptr);
    ObjectMask(const ObjectMask&) = delete;  // color_ may point into the mask itself
    ObjectMask& operator=(const ObjectMask&) = delete;
    bool operator()(int r, int c) const {
        // Inline: a flood asks once per pixel, and the colour's answer is nearly always the last one.
        if (color_ == nullptr) return in_front(r, c);
        const std::uint8_t* pixel = rgb_.data + r * rgb_.row_stride + c * rgb_.col_stride;
        const std::uint8_t red = pixel[0], green = pixel[rgb_.channel_stride], blue = pixel[2 * rgb_.channel_stride];
        const auto key = static_cast<std::uint32_t>(red | green << 8 | blue << 16);
        if (key != last_rgb_) {
            last_rgb_ = key;
            last_answer_ = (*color_)(red, green, blue);
        }
        return last_answer_;
    }
    // How many pixels after (r, c), stepping `step` (+1 or -1) along the row and short of column
    // `stop`, have (r, c)'s colour and so the mask's answer there: with a colour test a flat
    // face's run is answered by byte compares. 0 without one.
    int same_colour_run(int r, int c, int step, int stop) const {
        if (color_ == nullptr) return 0;
        const std::uint8_t* pixel = rgb_.data + r * rgb_.row_stride + c * rgb_.col_stride;
        const std::ptrdiff_t next = step * rgb_.col_stride, green = rgb_.channel_stride, blue = 2 * green;
        int n = 0;
        for (const std::uint8_t* p = pixel + next; c + (n + 1) * step != stop; p += next, ++n) {
            if (p[0] != pixel[0] || p[green] != pixel[green] || p[blue] != pixel[blue]) break;
        }
        return n;
    }

private:
    bool in_front(int r, int c) const;  // the foreground test

    const DepthView& depth_;
    const RgbView& rgb_;
    const Config& config_;
    const SupportPlane& support_;
    std::optional<ColorTest> own_color_;
    const ColorTest* color_ = nullptr;  // the colour test, or none: the foreground test
    // A face of one colour repeats it pixel after pixel (a flood walks along it): the last
    // colour's answer is kept. Not a 24-bit colour: nothing asked yet.
    mutable std::uint32_t last_rgb_ = 0xFFFFFFFFu;
    mutable bool last_answer_ = false;
};

// Object regions: the 8-connected components of the ObjectMask, components smaller than
// min_object_area_px dropped, found only where they are asked about (the pipeline's path): the
// first question about a pixel of an object floods the object (its component), so a frame costs
// the area of the objects its candidates touch, not the image's. The state plane stays allocated
// across frames of one size; a new frame clears only the pixels the last one touched.
//
// A component that is no container is split into the pieces that no depth step crosses
// (split_at_steps): touching objects of different heights (a pile) are two. One larger than an
// object stays whole where a piece of it is larger than an object too (a bin's walls, a shelf).
//
// A container (split_container): with a camera and the foreground test, a region larger than
// max_object_size_m across (in 3-D), wholly in the image, that holds its own support is split by
// it. Objects in a bin rest on its floor, not on the table: the bin, its walls and its objects
// form one region in front of the table. Its floor is the support among the region's grid
// samples, of the planes parallel to the frame's support within 10 degrees (seen from the side, a
// near wall's outer face holds more samples than the floor): fit_support_plane's draws, or where
// they find none, fit_parallel_plane's planes through each sample (3 of whose inliers must lie
// farther than half a wall from the outside). It is the floor where the region encloses it: at
// most half of the region's border with the outside (valid pixels off the mask) is floor. A
// slab's top, or a sagging floor that bulges in front of the plane fitted to it, runs out to that
// border; a bin's floor ends at its walls. The floor's pixels are then off the objects, and what stands in front of
// it splits into pieces: those on the region's border are the container's walls and rims
// (fixture() is true), the others its objects. A region that runs off the image encloses nothing
// that is known, its outline going on beyond the frame: it is no container. That is the ring of
// walls and the structure around a bin whose floor is the frame's support (the ARC frames).
class ObjectRegions {
public:
    //! A new frame. The images, config and plane must outlive the questions (see ObjectMask).
    void reset(const DepthView& depth, const RgbView& rgb, const Config& config, const SupportPlane& support,
               const std::optional<Camera>& camera = std::nullopt);
    // The region at pixel (r, c): 0 off the objects (outside the mask, in a component smaller
    // than min_object_area_px, or on a container's floor); else the region's number, 1, 2, ...
    // in the order first asked about.
    int at(int r, int c);
    //! The first pixel of a region in raster order, r * cols + c: its place in a whole-image labelling's scan.
    int first_pixel(int region) const { return regions_[static_cast<std::size_t>(region)].first_pixel; }
    //! The diagonal of a region's bounding box, in pixels (what max_object_size is compared with).
    double extent_px(int region) const { return regions_[static_cast<std::size_t>(region)].diagonal(); }
    //! Whether a region is a container's wall or rim (split_container): a fixture, whatever its size.
    bool fixture(int region) const { return regions_[static_cast<std::size_t>(region)].fixture; }
    // Whether a region is larger across than max_object_size: in metres at depth_m with a camera,
    // else in pixels. A bin's walls or a shelf, which no grasp lifts: a fixture too.
    bool larger_than_an_object(int region, double depth_m) const;

private:
    struct Region {
        int area = 0;
        int first_pixel = 0;
        int first_row = 0, last_row = 0, first_col = 0, last_col = 0;  // its bounding box
        std::size_t runs_begin = 0, runs_end = 0;                      // its runs in runs_
        bool fixture = false;
        double diagonal() const { return std::hypot(last_row - first_row + 1, last_col - first_col + 1); }
    };

    void flood(int r, int c, int region, bool again);
    int grow_run(int y, int x, int region, bool again);
    bool split_container(int region);  // whether it was a container
    bool has_step(const Region& g) const;
    void split_at_steps(int region);
    double median_depth(const Region& g);
    std::optional<SupportPlane> container_floor(const Region& g);
    void mark_outside(const Region& g);
    void mark_interior_samples();
    void trace_outline();
    bool runs_off_image(const Region& g) const;  // whether it reaches an edge of the image
    bool touches_outside(int r, int c) const;
    bool across_step(int r0, int c0, int r1, int c1) const;
    // 1 where both are readings more than max_step_m_ apart, else 0 (see across_step).
    int readings_across_step(float z0, float z1) const {
        return has_reading(z0) & has_reading(z1) & static_cast<int>(std::abs(z1 - z0) > max_step_m_);
    }
    void mark_walls(const Region& g, const SupportPlane& floor, const Eigen::Vector3d& normal);
    void flood_piece(int start, int region);
    template <class PixelFn>
    void for_each_pixel(const Region& g, PixelFn&& fn) const;

    std::optional<ObjectMask> mask_;
    std::optional<ColorTest> color_;  // kept across frames while the config asks for the same test
    int min_area_ = 0;
    float max_step_m_ = 0.0f;  // a depth step between neighbours: twice edge_threshold (across_step)
    bool float_rows_ = false;  // whether depth_'s rows can be read as float arrays
    DepthView depth_;
    const Config* config_ = nullptr;
    std::optional<Camera> camera_;
    SupportPlane support_;                           // the frame's support
    std::optional<Eigen::Vector3d> support_normal_;  // the frame's support, in the camera frame
    cv::Mat1i state_;                   // 0 not yet asked, -1 off the mask, else the region (see split_container)
    std::vector<int> off_mask_;         // pixels whose state is -1, and
    std::vector<int> runs_;             // the regions' runs (first, last pixel): what reset clears
    std::vector<int> stack_;            // the flood's runs to look beside: (row, first column, last column)
    std::vector<Region> regions_;       // index 0 unused
    std::vector<PlaneSample> samples_;  // a region's grid samples, for its floor
    std::vector<bool> interior_;        // whether each lies farther than half a wall from the outside
    std::vector<int> region_runs_;      // a region's runs while split_at_steps floods it again
    std::vector<double> depths_;        // a region's depths, for their median
    // A container's pixels in front of its floor, on its floor plan (mark_walls).
    struct PlanPoint {
        int pixel;
        Eigen::Vector2d at;  // metres along the plan's two axes
    };
    std::vector<PlanPoint> plan_;
    std::vector<Eigen::Vector2d> outline_;  // its border pixels (touching the outside) on the plan
    std::vector<int> outline_pixels_;       // a container's pixels that touch the outside
    cv::Mat1b outside_;                     // a region's padded box: 1 the region, 2 outside it, 3 its outline
    cv::Point outside_origin_;              // the image pixel of outside_'s (0, 0)
    cv::Mat1b not_outside_;                 // outside_'s box: 0 on the outside's pixels with a reading
    cv::Mat1f outside_distance_;            // pixels from the nearest of them
    cv::Mat1b plan_raster_;                 // 0 where the outer edge lies, else 255
    cv::Mat1f plan_distance_;               // cells from the outer edge
};

//! The object test, checked: color needs an RGB image (std::invalid_argument naming rgb).
ObjectTest resolved_object_test(const Config& config, const RgbView& rgb);

// The supporting plane, fit_support_plane within half of foreground_min_height_m, fitted once
// for both its readers: the search's slope test (with a camera) and the foreground object test
// (when resolved_object_test gives foreground). Not found (and not fitted) when neither needs it.
SupportPlane support_plane_for(const DepthView& depth, const RgbView& rgb, const std::optional<Camera>& camera,
                               const Config& config);

}  // namespace graspfind
