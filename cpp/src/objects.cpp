#include "graspfind/objects.hpp"

#include "graspfind/depth.hpp"
#include "statistics.hpp"

#include <Eigen/Geometry>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <stdexcept>

namespace graspfind {

ObjectTest resolved_object_test(const Config& config, const RgbView& rgb) {
    if (config.object_test == ObjectTest::color && rgb.empty()) {
        throw std::invalid_argument(
            "rgb: config.object_test is color, which needs an RGB image; pass rgb or use "
            "object_test foreground");
    }
    return config.object_test;
}

SupportPlane support_plane_for(const DepthView& depth, const RgbView& rgb, const std::optional<Camera>& camera,
                               const Config& config) {
    const bool needed = camera || resolved_object_test(config, rgb) == ObjectTest::foreground;
    return needed ? fit_support_plane(depth, config.foreground_min_height_m / 2.0) : SupportPlane{};
}

ObjectMask::ObjectMask(const DepthView& depth, const RgbView& rgb, const Config& config, const SupportPlane& support,
                       const ColorTest* color)
    : depth_(depth), rgb_(rgb), config_(config), support_(support) {
    if (resolved_object_test(config, rgb) != ObjectTest::color) return;
    if (color == nullptr) color = &own_color_.emplace(config);
    color_ = color;
}

bool ObjectMask::in_front(int r, int c) const {
    if (!support_.found) return false;
    const double z = depth_.at(r, c);
    return valid_depth(z) && support_.in_front(c, r, z, config_.foreground_min_height_m);
}

void ObjectRegions::reset(const DepthView& depth, const RgbView& rgb, const Config& config, const SupportPlane& support,
                          const std::optional<Camera>& camera) {
    if (state_.rows != depth.rows || state_.cols != depth.cols) {
        state_.create(depth.rows, depth.cols);
        state_.setTo(0);
    } else {
        int* state = state_.ptr<int>(0);  // continuous: created here
        for (const int i : off_mask_) state[i] = 0;
        for (std::size_t k = 0; k < runs_.size(); k += 2) std::fill(state + runs_[k], state + runs_[k + 1] + 1, 0);
    }
    off_mask_.clear();
    runs_.clear();
    regions_.assign(1, Region{});
    // Building a ColorTest costs its tables (about 1% of a frame): kept while the config is the same.
    const bool color = resolved_object_test(config, rgb) == ObjectTest::color;
    if (color && !(color_ && color_->same_test(config))) color_.emplace(config);
    mask_.emplace(depth, rgb, config, support, color ? &*color_ : nullptr);
    min_area_ = config.min_object_area_px;
    max_step_m_ = static_cast<float>(2.0 * config.edge_threshold);
    float_rows_ = depth.type == DepthType::float32 && depth.rows_contiguous();
    depth_ = depth;
    config_ = &config;
    camera_ = camera;
    support_ = support;
    // Containers are split only under the foreground test, with a camera (3-D sizes and normals).
    support_normal_.reset();
    if (camera && !color) support_normal_ = support.normal(*camera);
}

int ObjectRegions::at(int r, int c) {
    int& state = state_(r, c);
    if (state == 0) {
        if (!(*mask_)(r, c)) {
            state = -1;
            off_mask_.push_back(r * state_.cols + c);
            return 0;
        }
        regions_.push_back(Region{});
        const int region = static_cast<int>(regions_.size()) - 1;
        flood(r, c, region, false);
        // (r, c) may now be on a container's floor (< 0), or in one of the pieces of either split.
        if (!split_container(region)) split_at_steps(region);
    }
    if (state < 0) return 0;
    return regions_[static_cast<std::size_t>(state)].area >= min_area_ ? state : 0;
}

// Whether neighbours (r0, c0) and (r1, c1) lie across a depth step: both have readings more than
// twice edge_threshold apart, a step whose central difference alone passes it. A surface steeper
// than that from one pixel to the next (84 degrees to the ray at the default) is no surface a
// pad could hold. A hole joins, as the mask alone would. In float, as has_step's scan of float
// rows reads it.
bool ObjectRegions::across_step(int r0, int c0, int r1, int c1) const {
    if (float_rows_) return readings_across_step(depth_.row<float>(r0)[c0], depth_.row<float>(r1)[c1]);
    return readings_across_step(static_cast<float>(depth_.at(r0, c0)), static_cast<float>(depth_.at(r1, c1)));
}

// A scanline flood: the region grows a row run at a time, and each run looks for new runs in the
// rows above and below, one pixel beyond either end (8-connectivity). Every pixel's mask test is
// asked once, when its state leaves 0. `again`: split_at_steps floods a region's own pixels
// again, into pieces: the mask is not asked (the first flood asked every neighbour, so a pixel
// still at 0 is on it), and no run crosses a depth step, so that a pixel across one from the
// piece keeps state 0, for its own piece or for this one by another path.
void ObjectRegions::flood(int r, int c, int region, bool again) {
    const int cols = state_.cols;
    Region& out = regions_[static_cast<std::size_t>(region)];
    out.first_pixel = r * cols + c;
    out.first_row = out.last_row = r;
    out.first_col = out.last_col = c;
    out.runs_begin = runs_.size();
    stack_.clear();
    grow_run(r, c, region, again);
    while (!stack_.empty()) {
        const int x1 = stack_.back();
        stack_.pop_back();
        const int x0 = stack_.back();
        stack_.pop_back();
        const int y = stack_.back();
        stack_.pop_back();
        out.area += x1 - x0 + 1;
        out.first_pixel = std::min(out.first_pixel, y * cols + x0);
        out.first_row = std::min(out.first_row, y);
        out.last_row = std::max(out.last_row, y);
        out.first_col = std::min(out.first_col, x0);
        out.last_col = std::max(out.last_col, x1);
        for (const int ny : {y - 1, y + 1}) {
            if (ny < 0 || ny >= state_.rows) continue;
            int* row = state_.ptr<int>(ny);
            for (int nx = std::max(0, x0 - 1); nx <= std::min(cols - 1, x1 + 1); ++nx) {
                if (row[nx] != 0) continue;
                if (!again && !(*mask_)(ny, nx)) {
                    row[nx] = -1;
                    off_mask_.push_back(ny * cols + nx);
                    continue;
                }
                // Again, joined by any of its (up to three) neighbours in the run not across a step.
                bool joined = !again;
                for (int x = std::max(x0, nx - 1); x <= std::min(x1, nx + 1) && !joined; ++x)
                    joined = !across_step(y, x, ny, nx);
                if (joined) nx = grow_run(ny, nx, region, again);  // its last pixel: the next is off it or known
            }
        }
    }
    out.runs_end = runs_.size();
}

// Marks the run through (y, x), a mask pixel whose state is 0, as the region, extending it left
// and right while the mask holds (`again`: while no depth step lies between neighbours), and
// queues it; returns its last column.
int ObjectRegions::grow_run(int y, int x, int region, bool again) {
    const int cols = state_.cols;
    int* row = state_.ptr<int>(y);
    const auto extend = [&](int from, int step) {
        int end = from;
        for (int nx = from + step; nx >= 0 && nx < cols; nx += step) {
            if (row[nx] != 0) break;
            if (again) {
                if (across_step(y, nx - step, y, nx)) break;  // on the mask: left at 0
                row[nx] = region;
                end = nx;
                continue;
            }
            if (!(*mask_)(y, nx)) {
                row[nx] = -1;
                off_mask_.push_back(y * cols + nx);
                break;
            }
            row[nx] = region;
            end = nx;
            // The same colour further on gets the same answer: marked without asking.
            for (int run = mask_->same_colour_run(y, nx, step, step > 0 ? cols : -1); run > 0 && row[nx + step] == 0;
                 --run) {
                nx += step;
                row[nx] = region;
                end = nx;
            }
        }
        return end;
    };
    row[x] = region;
    const int x0 = extend(x, -1), x1 = extend(x, +1);
    stack_.insert(stack_.end(), {y, x0, x1});
    runs_.insert(runs_.end(), {y * cols + x0, y * cols + x1});
    return x1;
}

namespace {

// A container's pixels while it is split (all < 0, so at() reads them as off the objects until
// a piece takes them): its floor, and what stands in front of it: its walls and rims (their floor
// plan within container_wall_m of the container's outer edge) and what stands inside them.
constexpr int kFloor = -2, kWall = -3, kInside = -4;

}  // namespace

bool ObjectRegions::runs_off_image(const Region& g) const {
    return g.first_row == 0 || g.first_col == 0 || g.last_row + 1 == state_.rows || g.last_col + 1 == state_.cols;
}

template <class PixelFn>
void ObjectRegions::for_each_pixel(const Region& g, PixelFn&& fn) const {
    const int cols = state_.cols;
    for (std::size_t k = g.runs_begin; k < g.runs_end; k += 2) {
        const int y = runs_[k] / cols;
        for (int x = runs_[k] % cols; x <= runs_[k + 1] % cols; ++x) fn(y, x);
    }
}

// Marks in outside_ the pixels off region g's mask that its outline does not enclose: those a
// 4-connected path off the region joins to the edge of its bounding box (padded by a pixel). A
// sensor's noise drops pixels of a floor that stands as high as foreground_min_height_m (the
// simulated bins' 10 mm) out of the mask, a speckle of holes all over it, and those are no
// outside: read as one, nine tenths of a noisy bin's border was floor, and it was no container.
void ObjectRegions::mark_outside(const Region& g) {
    outside_origin_ = cv::Point(g.first_col - 1, g.first_row - 1);
    outside_.create(g.last_row - g.first_row + 3, g.last_col - g.first_col + 3);
    outside_.setTo(0);
    for_each_pixel(g, [&](int y, int x) { outside_(y - outside_origin_.y, x - outside_origin_.x) = 1; });
    cv::floodFill(outside_, cv::Point(0, 0), cv::Scalar(2), nullptr, cv::Scalar(0), cv::Scalar(0), 4);
}

// Whether an 8-neighbour of (r, c), a pixel of the region mark_outside last marked, is outside
// every region with a reading: on or behind the frame's support, and not enclosed by the region
// (a hole or the image's edge is not outside: nothing is known there).
bool ObjectRegions::touches_outside(int r, int c) const {
    for (int y = std::max(0, r - 1); y <= std::min(state_.rows - 1, r + 1); ++y) {
        const int* row = state_.ptr<int>(y);
        const std::uint8_t* reached = outside_.ptr<std::uint8_t>(y - outside_origin_.y);
        for (int x = std::max(0, c - 1); x <= std::min(state_.cols - 1, c + 1); ++x) {
            if (row[x] == -1 && reached[x - outside_origin_.x] == 2 && valid_depth(depth_.at(y, x))) return true;
        }
    }
    return false;
}

// How far a container's floor may tilt from the frame's support. It rests on that support, so the
// two are parallel but for the container's make and the fit's error: 0 degrees from above on the
// simulated bins, 5-6 from the fixed camera 60 degrees off vertical, which sees a strip of the floor
// beside the walls' feet. So 10 degrees, not max_surface_slope (45, how far a grasped top may
// lean): with that, at 320 x 240 the ARC bin's surround, 27 degrees off its floor, was taken for the
// floor of a container made of the bin's walls and surround, whose inner faces then passed for
// objects and were grasped (at 640 x 480 the fit had found a wall, by the luck of its samples).
constexpr double kFloorTiltRad = 10.0 * M_PI / 180.0;

// Marks in interior_ which of samples_ lie farther from the outside (mark_outside's, with a
// reading) than half a wall: container_wall_m, halved for a rim seen aslant. A container's floor
// lies inside its walls, so 3 of its samples do; others may lie on the outline (from the side,
// the foot of the near wall's outer face is level with the floor). On a real tabletop frame, a
// standing box joined to a seam between two tables, four samples on the box's foot (1-2 px from
// the table, an L along two faces) passed for a floor, and the box for a wall.
void ObjectRegions::mark_interior_samples() {
    not_outside_.create(outside_.size());
    for (int r = 0; r < outside_.rows; ++r) {
        for (int c = 0; c < outside_.cols; ++c) {
            const bool outside =
                outside_(r, c) == 2 && valid_depth(depth_.at(r + outside_origin_.y, c + outside_origin_.x));
            not_outside_(r, c) = outside ? 0 : 255;
        }
    }
    cv::distanceTransform(not_outside_, outside_distance_, cv::DIST_L2, cv::DIST_MASK_3);
    interior_.clear();
    for (const PlaneSample& s : samples_) {
        const float px =
            outside_distance_(static_cast<int>(s.v) - outside_origin_.y, static_cast<int>(s.u) - outside_origin_.x);
        interior_.push_back(px * s.z / camera_->fx >= config_->container_wall_m / 2.0);
    }
}

// The region's floor (see the class comment), or none.
std::optional<SupportPlane> ObjectRegions::container_floor(const Region& g) {
    // Its grid samples (the frame's support's grid) and their 3-D bounding box.
    const int step = support_grid_step(state_.rows, state_.cols);
    const int cols = state_.cols;
    samples_.clear();
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = -lo;
    for (std::size_t k = g.runs_begin; k < g.runs_end; k += 2) {
        const int y = runs_[k] / cols;
        if (y < step / 2 || (y - step / 2) % step != 0) continue;
        const int x0 = runs_[k] % cols, x1 = runs_[k + 1] % cols;
        const int first = x0 <= step / 2 ? step / 2 : step / 2 + (x0 - step / 2 + step - 1) / step * step;
        for (int x = first; x <= x1; x += step) {
            const double z = depth_.at(y, x);
            if (!valid_depth(z)) continue;
            const double w = 1.0 / z;
            samples_.push_back({static_cast<double>(x), static_cast<double>(y), w, 1.0 / w});
            const Eigen::Vector3d p = camera_->backproject(x, y, z);
            lo = lo.cwiseMin(p);
            hi = hi.cwiseMax(p);
        }
    }
    if (samples_.size() < 3 || !((hi - lo).norm() > config_->max_object_size_m)) return std::nullopt;
    // Only a plane parallel to the frame's support may be the floor: seen from the side, the near
    // wall's outer face holds more of the samples than the floor behind it, and would win.
    const double least_cos = std::cos(kFloorTiltRad);  // asked of every draw: computed once
    const auto parallel = [&](const SupportPlane& p) {
        const auto normal = p.normal(*camera_);
        return normal && std::abs(normal->dot(*support_normal_)) >= least_cos;
    };
    // First the draws of three, which take a floor at any tilt within kFloorTiltRad. Where they find
    // none, the plane through each sample parallel to the support: from 60 degrees off vertical the
    // floor shows on a few percent of the samples, which the draws found only by luck.
    const double tolerance_m = config_->foreground_min_height_m / 2.0;
    SupportPlane floor = fit_support_plane(samples_, step, tolerance_m, parallel);
    mark_outside(g);
    if (!parallel(floor)) {
        mark_interior_samples();
        floor = fit_parallel_plane(samples_, step, support_, tolerance_m, parallel, interior_);
    }
    if (!floor.found) return std::nullopt;
    // Enclosed: at most half of the region's border with the outside is floor. The border's
    // pixels are kept in outline_pixels_, from which trace_outline marks the outline that
    // mark_walls reads.
    std::size_t floor_border = 0;
    outline_pixels_.clear();
    for_each_pixel(g, [&](int y, int x) {
        if (!touches_outside(y, x)) return;
        outline_pixels_.push_back(y * cols + x);
        floor_border += floor.in_front(x, y, depth_.at(y, x), config_->foreground_min_height_m) ? 0 : 1;
    });
    if (outline_pixels_.empty() || 2 * floor_border > outline_pixels_.size()) return std::nullopt;
    trace_outline();
    return floor;
}

// Marks in outside_ (3) the container's outline: its pixels on its border with the outside, and
// those a chain of depth steps (across_step) joins to one. A sensor's inpainting fills the shadow
// beside a wall with a ramp from the rim to the table, a step of 20 mm a pixel between neighbours:
// no surface, yet its outer pixels touched the outside, and on the floor plan they lay 3 cm out from
// the rim (their depths are the table's, their columns past the wall's), so the rim was contents, an
// object, and was grasped. A wall's own border pixels (its rim's outer edge from above, the foot of
// its outer face from the side) meet the rest of it without a step.
// The ramp climbs from the table to the rim, so a chain goes on only towards the camera. One that
// crossed a step and back ran along every depth edge that met the border, and what it reached
// became wall: at fixed60 the near wall's rim and the mug and the can behind it; from above, the
// ducks under a bottle that leant out over the rim.
void ObjectRegions::trace_outline() {
    const int cols = state_.cols;
    const auto mark = [&](int y, int x) -> std::uint8_t& {
        return outside_(y - outside_origin_.y, x - outside_origin_.x);
    };
    stack_.clear();
    for (const int p : outline_pixels_) {
        mark(p / cols, p % cols) = 3;
        stack_.push_back(p);
    }
    while (!stack_.empty()) {
        const int p = stack_.back();
        stack_.pop_back();
        const int r = p / cols, c = p % cols;
        for (int y = std::max(0, r - 1); y <= std::min(state_.rows - 1, r + 1); ++y) {
            for (int x = std::max(0, c - 1); x <= std::min(cols - 1, c + 1); ++x) {
                if (mark(y, x) != 1 || !across_step(r, c, y, x)) continue;
                if (!(depth_.at(y, x) < depth_.at(r, c))) continue;  // towards the camera
                mark(y, x) = 3;
                stack_.push_back(y * cols + x);
            }
        }
    }
}

bool ObjectRegions::split_container(int region) {
    if (!support_normal_) return false;
    const Region g = regions_[static_cast<std::size_t>(region)];
    if (runs_off_image(g)) return false;  // its outline, and so what it encloses, is not known
    const auto floor = container_floor(g);
    if (!floor) return false;
    mark_walls(g, *floor, *floor->normal(*camera_));  // container_floor found the normal
    for_each_pixel(g, [&](int y, int x) {
        const int s = state_(y, x);
        if (s != kWall && s != kInside) return;
        regions_.push_back(Region{});
        flood_piece(y * state_.cols + x, static_cast<int>(regions_.size()) - 1);
    });
    return true;
}

// Marks the container's pixels kFloor, kWall or kInside. A wall stands on the container's outline
// and rises square to its floor, so wherever the camera sees it from (its rim, its inner face at a
// grazing angle), its points lie over a strip of the floor plan as wide as the wall: within
// container_wall_m of the plan's outer edge. The region's pixels on its border (touching the
// outside) trace that edge, at any height: seen from the side, the foot of a wall's outer face
// lies level with the floor, and is the outline there. An object leaning on a wall touches its
// inner face in the image, with no depth step between them; on the plan it stands inside the
// strip, and only its part within the strip goes to the wall. The plan's distances come from
// cv::distanceTransform over a raster of it (cells of container_wall_m / 8, coarser where the
// plan is larger than 512 cells across, so that no frame costs more than 513 x 513 cells).
void ObjectRegions::mark_walls(const Region& g, const SupportPlane& floor, const Eigen::Vector3d& normal) {
    // The plan's axes: two unit vectors square to the floor's normal.
    const Eigen::Vector3d e1 = normal.unitOrthogonal(), e2 = normal.cross(e1);
    const int cols = state_.cols;
    plan_.clear();
    outline_.clear();
    Eigen::Vector2d lo = Eigen::Vector2d::Constant(INFINITY), hi = -lo;
    for_each_pixel(g, [&](int y, int x) {
        const bool on_border = outside_(y - outside_origin_.y, x - outside_origin_.x) == 3;  // trace_outline's
        const double z = depth_.at(y, x);
        const bool in_front = floor.in_front(x, y, z, config_->foreground_min_height_m);
        if (!in_front) state_(y, x) = kFloor;
        if (!in_front && !on_border) return;
        const Eigen::Vector3d p = camera_->backproject(x, y, z);
        const Eigen::Vector2d at(e1.dot(p), e2.dot(p));
        if (in_front) plan_.push_back({y * cols + x, at});
        if (on_border) outline_.push_back(at);
        lo = lo.cwiseMin(at);
        hi = hi.cwiseMax(at);
    });
    if (plan_.empty()) return;
    int* state = state_.ptr<int>(0);  // continuous: created by reset
    const double wall = config_->container_wall_m;
    const Eigen::Vector2d span = hi - lo;
    if (!std::isfinite(span.x()) || !std::isfinite(span.y())) {  // points beyond double's range: no plan
        for (const PlanPoint& q : plan_) state[q.pixel] = kWall;
        return;
    }
    const double cell = std::max(wall / 8.0, std::max(span.x(), span.y()) / 512.0);
    const auto cell_of = [&](const Eigen::Vector2d& at) {
        return cv::Point(static_cast<int>((at.x() - lo.x()) / cell), static_cast<int>((at.y() - lo.y()) / cell));
    };
    const cv::Point last = cell_of(hi);
    plan_raster_.create(last.y + 1, last.x + 1);
    plan_raster_.setTo(255);
    // outline_ holds every border pixel, and container_floor accepted only a region with some.
    for (const Eigen::Vector2d& at : outline_) plan_raster_(cell_of(at)) = 0;
    cv::distanceTransform(plan_raster_, plan_distance_, cv::DIST_L2, cv::DIST_MASK_PRECISE);
    for (const PlanPoint& q : plan_) state[q.pixel] = plan_distance_(cell_of(q.at)) * cell <= wall ? kWall : kInside;
}

// Whether two 4-neighbours of the region lie across a depth step (across_step). Every region is
// asked, and most (a box, a can) have none, so each is read whole: float rows through pointers,
// without a branch a pixel, so that the scan vectorises; other views through across_step.
bool ObjectRegions::has_step(const Region& g) const {
    const int cols = state_.cols;
    for (std::size_t k = g.runs_begin; k < g.runs_end; k += 2) {
        const int y = runs_[k] / cols, x0 = runs_[k] % cols, x1 = runs_[k + 1] % cols;
        const int* below = y + 1 < state_.rows ? state_.ptr<int>(y + 1) : nullptr;
        const int region = state_(y, x0);
        if (!float_rows_) {
            for (int x = x0; x <= x1; ++x) {
                if (x < x1 && across_step(y, x, y, x + 1)) return true;
                if (below && below[x] == region && across_step(y, x, y + 1, x)) return true;
            }
            continue;
        }
        // Without a branch a pixel, so that the compiler vectorises it.
        const float* z = depth_.row<float>(y);
        int steps = 0;
        for (int x = x0; x < x1; ++x) steps |= readings_across_step(z[x], z[x + 1]);
        if (below) {
            const float* z_below = depth_.row<float>(y + 1);
            for (int x = x0; x <= x1; ++x)
                steps |= static_cast<int>(below[x] == region) & readings_across_step(z[x], z_below[x]);
        }
        if (steps) return true;
    }
    return false;
}

// The median depth of a region's runs' middle pixels (0 where none has a reading).
double ObjectRegions::median_depth(const Region& g) {
    const int cols = state_.cols;
    depths_.clear();
    for (std::size_t k = g.runs_begin; k < g.runs_end; k += 2) {
        const int middle = (runs_[k] + runs_[k + 1]) / 2;
        const double z = depth_.at(middle / cols, middle % cols);
        if (valid_depth(z)) depths_.push_back(z);
    }
    return depths_.empty() ? 0.0 : median_of(depths_);
}

// A region that is no container, split into its pieces that no depth step crosses: touching
// objects of different heights (a pile, a can against a box, a box on a box) are then objects of
// their own, as the fingers meet them, each with its own grasps. Flooded first by the mask alone,
// so that a container is judged whole (its floor, walls and objects), and then again by steps,
// the first piece keeping the region's number. A region without a step is left as it was.
void ObjectRegions::split_at_steps(int region) {
    const Region g = regions_[static_cast<std::size_t>(region)];
    if (!has_step(g)) return;
    const bool fixture_sized = larger_than_an_object(region, median_depth(g));
    // Its runs are the last in runs_ (flood appended them): cleared, and flooded again piece by piece.
    region_runs_.assign(runs_.begin() + static_cast<std::ptrdiff_t>(g.runs_begin), runs_.end());
    runs_.resize(g.runs_begin);
    int* state = state_.ptr<int>(0);  // continuous: created by reset
    const auto mark_runs = [&](int value) {
        for (std::size_t k = 0; k < region_runs_.size(); k += 2)
            std::fill(state + region_runs_[k], state + region_runs_[k + 1] + 1, value);
    };
    mark_runs(0);
    const int cols = state_.cols;
    const std::size_t first_new = regions_.size();
    regions_[static_cast<std::size_t>(region)] = Region{};
    int piece = 0;  // none yet: the first is `region`
    bool a_piece_is_fixture_sized = false;
    for (std::size_t k = 0; k < region_runs_.size(); k += 2) {
        for (int i = region_runs_[k]; i <= region_runs_[k + 1]; ++i) {
            if (state[i] != 0) continue;
            if (piece == 0) {
                piece = region;
            } else {
                regions_.push_back(Region{});
                piece = static_cast<int>(regions_.size()) - 1;
            }
            flood(i / cols, i % cols, piece, true);
            if (fixture_sized && !a_piece_is_fixture_sized)
                a_piece_is_fixture_sized =
                    larger_than_an_object(piece, median_depth(regions_[static_cast<std::size_t>(piece)]));
        }
    }
    if (!fixture_sized || !a_piece_is_fixture_sized) return;
    // Larger than an object, and so is one of its pieces: a bin's walls (its floor the frame's
    // support), a shelf, a slab with a box on it. It stays whole, a fixture, where its other pieces
    // (a wall's inner face, a board) would pass for objects. A region whose every piece is no larger
    // than an object is a pile of them, and stays split.
    regions_.resize(first_new);
    regions_[static_cast<std::size_t>(region)] = g;
    runs_.resize(g.runs_begin);
    runs_.insert(runs_.end(), region_runs_.begin(), region_runs_.end());
    mark_runs(region);
}

bool ObjectRegions::larger_than_an_object(int region, double depth_m) const {
    const double extent = extent_px(region);
    if (camera_) return extent * depth_m / camera_->fx > config_->max_object_size_m;
    return extent > config_->max_object_size_px;
}

// An 8-connected piece of a container in front of its floor, from pixel `start`: of its walls
// (kWall), a fixture, or of what stands inside them (kInside); a piece holds only pixels of its
// start's mark. A piece does not grow across a depth step (across_step), as no region does: seen
// from the side, an object stands in front of the far wall, beside it in the image but not
// touching it. Its pixels lie in the container's runs, which reset clears.
void ObjectRegions::flood_piece(int start, int region) {
    const int rows = state_.rows, cols = state_.cols;
    int* state = state_.ptr<int>(0);  // continuous: created by reset
    Region& out = regions_[static_cast<std::size_t>(region)];
    out.first_pixel = start;
    out.first_row = out.last_row = start / cols;
    out.first_col = out.last_col = start % cols;
    const int mark = state[start];
    out.fixture = mark == kWall;
    const auto take = [&](int i) {
        state[i] = region;
        stack_.push_back(i);
    };
    stack_.clear();
    take(start);
    while (!stack_.empty()) {
        const int i = stack_.back();
        stack_.pop_back();
        const int y = i / cols, x = i % cols;
        ++out.area;
        out.first_pixel = std::min(out.first_pixel, i);
        out.first_row = std::min(out.first_row, y);
        out.last_row = std::max(out.last_row, y);
        out.first_col = std::min(out.first_col, x);
        out.last_col = std::max(out.last_col, x);
        for (int ny = std::max(0, y - 1); ny <= std::min(rows - 1, y + 1); ++ny) {
            for (int nx = std::max(0, x - 1); nx <= std::min(cols - 1, x + 1); ++nx) {
                if (state[ny * cols + nx] == mark && !across_step(y, x, ny, nx)) {
                    take(ny * cols + nx);
                }
            }
        }
    }
}

}  // namespace graspfind
