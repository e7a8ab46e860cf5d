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
    const double z_plane = support_.depth_at(c, r);
    // Behind the camera, the plane's depth is negative: everything there is in front.
    const bool in_front = z_plane <= 0.0 || z_plane - z >= config_.foreground_min_height_m;
    return valid_depth(z) && in_front;
}

void ObjectRegions::reset(const DepthView& depth, const RgbView& rgb, const Config& config,
                          const SupportPlane& support) {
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
        flood(r, c, static_cast<int>(regions_.size()) - 1);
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

}  // namespace graspfind
