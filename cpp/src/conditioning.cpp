#include "graspfind/conditioning.hpp"

#include "graspfind/depth.hpp"
#include "statistics.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <climits>
#include <cmath>
#include <type_traits>

namespace graspfind {
namespace {

constexpr int kMinNoiseSamples = 50;
constexpr int kPatchHalfPx = 8;    // a patch spans 17 x 17 pixels,
constexpr int kPatchStridePx = 2;  // read at every other pixel: 9 x 9 readings
// About this many patches a frame, spaced evenly: their lower quartile is sigma within a few
// percent, and a 640 x 480 frame's 280 (32 px apart) cost a fifth of what 1,200 did.
constexpr double kNoisePatches = 300.0;
constexpr double kMaxPatchSpacingPx = 32.0;

// The RMS residual of the least-squares plane through a full patch's inverse depths at (r, c),
// or a negative number where a reading is missing. On the square grid of offsets the normal
// equations are diagonal: w = mean + a du + b dv with a = sum(du w) / sum(du^2), likewise b.
// T is the element type read through row pointers where the rows are arrays of it (the patches
// read some 100,000 pixels a frame: DepthView::at's switch on the type is a third of the time),
// void to read through at().
template <typename T>
double patch_rms(const DepthView& depth, int r, int c) {
    double sum_w = 0.0, sum_uw = 0.0, sum_vw = 0.0, sum_ww = 0.0, sum_uu = 0.0;
    int n = 0;
    for (int dv = -kPatchHalfPx; dv <= kPatchHalfPx; dv += kPatchStridePx) {
        [[maybe_unused]] const T* row = nullptr;
        if constexpr (!std::is_void_v<T>) row = depth.row<T>(r + dv);
        for (int du = -kPatchHalfPx; du <= kPatchHalfPx; du += kPatchStridePx) {
            double z;
            if constexpr (std::is_void_v<T>) {
                z = depth.at(r + dv, c + du);
            } else {
                z = static_cast<double>(row[c + du]);
            }
            if (!valid_depth(z)) return -1.0;
            const double w = 1.0 / z;
            sum_w += w;
            sum_uw += du * w;
            sum_vw += dv * w;
            sum_ww += w * w;
            sum_uu += du * du;  // the same sum for dv
            ++n;
        }
    }
    const double mean = sum_w / n;
    // The residual sum of squares: sum (w - mean)^2 less what the two slopes explain.
    const double rss = (sum_ww - n * mean * mean) - (sum_uw * sum_uw + sum_vw * sum_vw) / sum_uu;
    return std::sqrt(std::max(rss, 0.0) / (n - 3));
}

// The patch centres along an axis of n pixels, `spacing` apart, laid out from the middle so that
// the set is its own mirror image (p and n - 1 - p): a mirrored frame is read at the mirrored
// patches. (Laying them from the start and adding each one's mirror doubled them: 1,200 patches
// on a 640 x 480 frame, 15% of a clean frame's find_grasp.)
std::vector<int> patch_centres(int n, double spacing) {
    std::vector<int> centres;
    for (double q = (n - 1) / 2.0 - spacing / 2.0; q >= kPatchHalfPx; q -= spacing) {
        const int p = static_cast<int>(q);  // floor: q >= kPatchHalfPx > 0
        centres.push_back(p);
        centres.push_back(n - 1 - p);  // n - 1 - p + kPatchHalfPx < n, as p >= kPatchHalfPx
    }
    std::sort(centres.begin(), centres.end());
    centres.erase(std::unique(centres.begin(), centres.end()), centres.end());
    return centres;
}

}  // namespace

NoiseEstimate estimate_noise(const DepthView& depth) {
    std::vector<double> rms, depths;
    // kNoisePatches over the frame, but never further apart than kMaxPatchSpacingPx (nor nearer
    // than a patch's half-width: neighbours then share half their readings).
    const double spacing = std::clamp(std::sqrt(static_cast<double>(depth.rows) * depth.cols / kNoisePatches),
                                      kPatchHalfPx + 1.0, kMaxPatchSpacingPx);
    const std::vector<int> rows = patch_centres(depth.rows, spacing), cols = patch_centres(depth.cols, spacing);
    const bool by_rows = depth.rows_contiguous(), floats = depth.type == DepthType::float32;
    for (const int r : rows) {
        for (const int c : cols) {
            const double patch = !by_rows ? patch_rms<void>(depth, r, c)
                                 : floats ? patch_rms<float>(depth, r, c)
                                          : patch_rms<double>(depth, r, c);
            if (patch < 0.0) continue;
            rms.push_back(patch);
            depths.push_back(depth.at(r, c));
        }
    }
    NoiseEstimate noise;
    if (static_cast<int>(rms.size()) < kMinNoiseSamples) return noise;
    noise.samples = static_cast<int>(rms.size());
    // The lower quartile: a patch across an edge or a curve has a large RMS, and in a small or
    // crowded frame such patches can be most of them. On noise alone a patch's RMS over its 78
    // degrees of freedom is sigma * sqrt(chi2(78) / 78), whose lower quartile is 0.946 sigma.
    const auto quartile = rms.begin() + static_cast<std::ptrdiff_t>(rms.size() / 4);
    std::nth_element(rms.begin(), quartile, rms.end());
    noise.sigma_1m = *quartile / 0.946;
    noise.reference_m = median_of(depths);
    return noise;
}

namespace {

// fill_holes' planes, rows x cols in C order: the copy, and for each pixel 0 where it has a reading,
// else the length of the shortest bounded run of holes through it so far (INT_MAX: none yet).
struct HolePlanes {
    std::vector<float>& out;
    std::vector<int>& run;
    int rows, cols;
    // The rows and columns with a hole: the passes after the copy read only those (a sensor's
    // frame has holes on a few percent of its pixels, mostly beside its edges).
    std::vector<unsigned char> row_has_hole = std::vector<unsigned char>(static_cast<std::size_t>(rows), 0);
    std::vector<unsigned char> column_has_hole = std::vector<unsigned char>(static_cast<std::size_t>(cols), 0);

    std::size_t index(int r, int c) const {
        return static_cast<std::size_t>(r) * static_cast<std::size_t>(cols) + static_cast<std::size_t>(c);
    }
    // A run of `length` holes from `first` (`step` apart in memory) bounded by the readings
    // `before` and `after` takes the farther reading wherever it is the shortest yet.
    void fill_run(std::size_t first, std::size_t step, int length, float before, float after) {
        const float far = std::max(before, after);
        for (int j = 0; j < length; ++j) {
            const std::size_t at = first + static_cast<std::size_t>(j) * step;
            if (length < run[at]) {
                run[at] = length;
                out[at] = far;
            }
        }
    }
};

// The copy, each hole marked: returns how many pixels have no reading.
int copy_marking_holes(const DepthView& depth, HolePlanes& p) {
    int holes = 0;
    const bool float_rows = depth.type == DepthType::float32 && depth.rows_contiguous();
    unsigned char* column_has_hole = p.column_has_hole.data();
    for (int r = 0; r < p.rows; ++r) {
        const float* row = float_rows ? depth.row<float>(r) : nullptr;
        float* o = p.out.data() + p.index(r, 0);
        int* n = p.run.data() + p.index(r, 0);
        int row_holes = 0;
        // Without a branch on the reading (holes come at random), and in float where the rows are
        // float arrays (has_reading) so that the compiler vectorises it.
        const auto mark = [&](int c, float z, int hole) {
            o[c] = hole ? 0.0f : z;
            n[c] = hole ? INT_MAX : 0;
            row_holes += hole;
            column_has_hole[c] |= static_cast<unsigned char>(hole);
        };
        if (float_rows) {
            for (int c = 0; c < p.cols; ++c) mark(c, row[c], 1 - has_reading(row[c]));
        } else {
            for (int c = 0; c < p.cols; ++c) {
                const double z = depth.at(r, c);
                mark(c, static_cast<float>(z), valid_depth(z) ? 0 : 1);
            }
        }
        p.row_has_hole[static_cast<std::size_t>(r)] = row_holes > 0 ? 1 : 0;
        holes += row_holes;
    }
    return holes;
}

void fill_row_runs(HolePlanes& p) {
    for (int r = 0; r < p.rows; ++r) {
        if (!p.row_has_hole[static_cast<std::size_t>(r)]) continue;
        const int* run = p.run.data() + p.index(r, 0);
        for (int c = 0; c < p.cols;) {
            // Readings are skipped 8 at a time, an OR of 8 that the compiler vectorises: most of a
            // row is readings, and a branch a pixel was most of a noisy frame's filling.
            while (c + 8 <= p.cols && (run[c] | run[c + 1] | run[c + 2] | run[c + 3] | run[c + 4] | run[c + 5] |
                                       run[c + 6] | run[c + 7]) == 0) {
                c += 8;
            }
            if (c == p.cols) break;  // the skip reached the row's end
            if (run[c] == 0) {
                ++c;
                continue;
            }
            const int start = c;
            while (c < p.cols && p.run[p.index(r, c)] != 0) ++c;
            if (start > 0 && c < p.cols) {  // a run that reaches the border has no far side known
                p.fill_run(p.index(r, start), 1, c - start, p.out[p.index(r, start - 1)], p.out[p.index(r, c)]);
            }
        }
    }
}

// The columns in blocks of 16 read row by row (a cache line a row, not a line a pixel), each
// column's open run kept: its first row, -1 where none is open, -2 before its first reading.
void fill_column_runs(HolePlanes& p) {
    constexpr int kBlock = 16;
    for (int c0 = 0; c0 < p.cols; c0 += kBlock) {
        const int width = std::min(kBlock, p.cols - c0);
        const auto block = p.column_has_hole.begin() + c0;
        if (std::none_of(block, block + width, [](unsigned char h) { return h != 0; })) continue;
        int start[kBlock];
        std::fill(start, start + kBlock, -2);
        for (int r = 0; r < p.rows; ++r) {
            for (int k = 0; k < width; ++k) {
                const int c = c0 + k;
                if (p.run[p.index(r, c)] != 0) {
                    if (start[k] == -1) start[k] = r;
                    continue;
                }
                if (start[k] >= 0)
                    p.fill_run(p.index(start[k], c), static_cast<std::size_t>(p.cols), r - start[k],
                               p.out[p.index(start[k] - 1, c)], p.out[p.index(r, c)]);
                start[k] = -1;
            }
        }
    }
}

// Each pixel that has a reading, is away from the edges (keep is 0) and has readings in its
// window takes their mean (sum / count). Arithmetic, not a branch, and restrict pointers, so that
// the divisions vectorise: w is 1 where the pixel takes the mean, else 0, and w * mean + (1 - w) * z
// is then exactly one of the two (both finite: count < 1 only where no mean is taken).
void blend_row(float* __restrict row, const float* __restrict sum, const std::uint16_t* __restrict count,
               const std::uint8_t* __restrict keep, int cols) {
    for (int c = 0; c < cols; ++c) {
        // Copies: std::max of an array's element is a branch.
        const float z = row[c], n = static_cast<float>(count[c]);
        const float w = static_cast<float>(z > 0.0f) * static_cast<float>(keep[c] == 0) * static_cast<float>(n > 0.5f);
        const float mean = sum[c] / std::max(n, 1.0f);
        row[c] = w * mean + (1.0f - w) * z;
    }
}

}  // namespace

FilledHoles fill_holes(const DepthView& depth, std::vector<float>& out, std::vector<int>& run) {
    HolePlanes planes{out, run, depth.rows, depth.cols};
    out.resize(planes.index(depth.rows, 0));
    run.resize(planes.index(depth.rows, 0));
    const int holes = copy_marking_holes(depth, planes);
    if (holes == 0) return {};
    fill_row_runs(planes);
    fill_column_runs(planes);
    int filled = 0;
    for (int r = 0; r < depth.rows; ++r) {
        if (!planes.row_has_hole[static_cast<std::size_t>(r)]) continue;
        const int* length = run.data() + planes.index(r, 0);
        for (int c = 0; c < depth.cols; ++c) filled += (length[c] != 0 && length[c] != INT_MAX) ? 1 : 0;
    }
    return {holes, filled};
}

void smooth_away_from_edges(std::vector<float>& depth, int rows, int cols, const std::vector<int>& edges, int radius,
                            SmoothingScratch& scratch) {
    // cv::Mat headers over the caller's buffer: OpenCV's box filter and dilation are the fast
    // separable passes; only the blend is written here. The scratch planes keep their buffers.
    cv::Mat1f z(rows, cols, depth.data());
    scratch.valid.create(rows, cols);
    for (int r = 0; r < rows; ++r) {
        const float* row = z.ptr<float>(r);
        std::uint8_t* v = scratch.valid.ptr<std::uint8_t>(r);
        for (int c = 0; c < cols; ++c) v[c] = row[c] > 0.0f ? 1 : 0;
    }
    scratch.near_edge.create(rows, cols);
    scratch.near_edge.setTo(0);
    for (const int e : edges) scratch.near_edge(e / cols, e % cols) = 255;
    const int side = 2 * radius + 1;
    cv::dilate(scratch.near_edge, scratch.near_edge, cv::getStructuringElement(cv::MORPH_RECT, {side, side}));
    cv::boxFilter(z, scratch.sum, CV_32F, {side, side}, {-1, -1}, false, cv::BORDER_REPLICATE);
    // The readings a window counts, in integers: exact, and OpenCV's 8-bit box filter is some
    // twice as fast as its float one (the float sum is the smoothing's costliest pass).
    cv::boxFilter(scratch.valid, scratch.count, CV_16U, {side, side}, {-1, -1}, false, cv::BORDER_REPLICATE);
    for (int r = 0; r < rows; ++r) {
        blend_row(z.ptr<float>(r), scratch.sum.ptr<float>(r), scratch.count.ptr<std::uint16_t>(r),
                  scratch.near_edge.ptr<std::uint8_t>(r), cols);
    }
}

Config adapted_to_noise(const Config& config, double sigma_m) {
    Config adapted = config;
    if (!(sigma_m > 0.0)) return adapted;
    adapted.edge_threshold = std::max(config.edge_threshold, 3.0 * sigma_m);
    adapted.flatness_tolerance_m = std::max(config.flatness_tolerance_m, 4.0 * sigma_m);
    adapted.foreground_min_height_m = std::max(config.foreground_min_height_m, 4.0 * sigma_m);
    return adapted;
}

}  // namespace graspfind
