#include "graspfind/objects.hpp"

#include "graspfind/depth.hpp"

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
    depth_ = depth;
    config_ = &config;
    camera_ = camera;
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
        flood(r, c, region);
        split_container(region);  // (r, c) may now be on its floor (< 0) or in one of its pieces
    }
    if (state < 0) return 0;
    return regions_[static_cast<std::size_t>(state)].area >= min_area_ ? state : 0;
}

// A scanline flood: the region grows a row run at a time, and each run looks for new runs in the
// rows above and below, one pixel beyond either end (8-connectivity). Every pixel's mask test is
// asked once, when its state leaves 0.
void ObjectRegions::flood(int r, int c, int region) {
    const int cols = state_.cols;
    Region& out = regions_[static_cast<std::size_t>(region)];
    out.first_pixel = r * cols + c;
    out.first_row = out.last_row = r;
    out.first_col = out.last_col = c;
    out.runs_begin = runs_.size();
    stack_.clear();
    grow_run(r, c, region);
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
                if ((*mask_)(ny, nx)) {
                    nx = grow_run(ny, nx, region);  // the run's last pixel: the next is off the mask or known
                } else {
                    row[nx] = -1;
                    off_mask_.push_back(ny * cols + nx);
                }
            }
        }
    }
    out.runs_end = runs_.size();
}

// Marks the run through (y, x), a mask pixel whose state is 0, as the region, extending it left
// and right while the mask holds, and queues it; returns its last column.
int ObjectRegions::grow_run(int y, int x, int region) {
    const int cols = state_.cols;
    int* row = state_.ptr<int>(y);
    const auto extend = [&](int from, int step) {
        int end = from;
        for (int nx = from + step; nx >= 0 && nx < cols && row[nx] == 0; nx += step) {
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
// a piece takes them): its floor, and what stands in front of it on and inside its border.
constexpr int kFloor = -2, kInFrontOnBorder = -3, kInFrontInside = -4;

}  // namespace

template <class PixelFn>
void ObjectRegions::for_each_pixel(const Region& g, PixelFn&& fn) const {
    const int cols = state_.cols;
    for (std::size_t k = g.runs_begin; k < g.runs_end; k += 2) {
        const int y = runs_[k] / cols;
        for (int x = runs_[k] % cols; x <= runs_[k + 1] % cols; ++x) fn(y, x);
    }
}

// Whether an 8-neighbour of (r, c) is outside every region with a reading: on or behind the
// frame's support (a hole or the image's edge is not outside: nothing is known there).
bool ObjectRegions::touches_outside(int r, int c) const {
    for (int y = std::max(0, r - 1); y <= std::min(state_.rows - 1, r + 1); ++y) {
        const int* row = state_.ptr<int>(y);
        for (int x = std::max(0, c - 1); x <= std::min(state_.cols - 1, c + 1); ++x) {
            if (row[x] == -1 && valid_depth(depth_.at(y, x))) return true;
        }
    }
    return false;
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
    const SupportPlane floor = fit_support_plane(samples_, step, config_->foreground_min_height_m / 2.0);
    const auto normal = floor.normal(*camera_);
    if (!normal || std::abs(normal->dot(*support_normal_)) < std::cos(config_->max_surface_slope)) return std::nullopt;
    // Enclosed: at most half of the region's border with the outside is floor.
    long long border = 0, floor_border = 0;
    for_each_pixel(g, [&](int y, int x) {
        if (!touches_outside(y, x)) return;
        ++border;
        floor_border += floor.in_front(x, y, depth_.at(y, x), config_->foreground_min_height_m) ? 0 : 1;
    });
    if (border == 0 || 2 * floor_border > border) return std::nullopt;
    return floor;
}

void ObjectRegions::split_container(int region) {
    if (!support_normal_) return;
    const Region g = regions_[static_cast<std::size_t>(region)];
    const auto floor = container_floor(g);
    if (!floor) return;
    for_each_pixel(g, [&](int y, int x) {
        const bool in_front = floor->in_front(x, y, depth_.at(y, x), config_->foreground_min_height_m);
        state_(y, x) = !in_front ? kFloor : touches_outside(y, x) ? kInFrontOnBorder : kInFrontInside;
    });
    // touches_outside reads only -1: the marks above leave its answers as they were.
    for_each_pixel(g, [&](int y, int x) {
        const int s = state_(y, x);
        if (s != kInFrontOnBorder && s != kInFrontInside) return;
        regions_.push_back(Region{});
        flood_piece(y * state_.cols + x, static_cast<int>(regions_.size()) - 1);
    });
}

// An 8-connected piece of a container in front of its floor (its marks kInFront*), from pixel
// `start`; a piece with a pixel on the container's border is a fixture. A piece does not grow
// across a depth edge (neighbours more than twice edge_threshold apart, a step whose central
// difference alone passes it): seen from the side, an object stands in front of the far wall,
// beside it in the image but not touching it. Its pixels lie in the container's runs, which reset
// clears.
void ObjectRegions::flood_piece(int start, int region) {
    const int rows = state_.rows, cols = state_.cols;
    const double max_step_m = 2.0 * config_->edge_threshold;
    int* state = state_.ptr<int>(0);  // continuous: created by reset
    Region& out = regions_[static_cast<std::size_t>(region)];
    out.first_pixel = start;
    out.first_row = out.last_row = start / cols;
    out.first_col = out.last_col = start % cols;
    const auto take = [&](int i) {
        out.fixture = out.fixture || state[i] == kInFrontOnBorder;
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
                const int s = state[ny * cols + nx];
                if ((s == kInFrontOnBorder || s == kInFrontInside) &&
                    std::abs(depth_.at(ny, nx) - depth_.at(y, x)) <= max_step_m) {
                    take(ny * cols + nx);
                }
            }
        }
    }
}

}  // namespace graspfind
