#include "graspfind/conditioning.hpp"

#include "cpu.hpp"
#include "graspfind/depth.hpp"
#include "graspfind/gradient.hpp"
#include "kernels/holes_avx2.hpp"
#include "kernels/smoothing_avx2.hpp"
#include "statistics.hpp"

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstring>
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

// fill_holes' planes, rows x cols in C order: the copy; a byte a pixel, 0 where it has a reading,
// kOpen where it is a hole no run has filled yet, kFilled where one has; and at each filled hole
// the length of the shortest bounded run of holes through it so far (read only there). The passes
// after the copy read only the rows with a hole (a sensor's frame has holes on a few percent of
// its pixels, mostly beside its edges, often in a fifth of its rows, and in all of them where a
// stereo camera's band at one side has none). A byte, not the length's int, where the passes look
// for holes: a fourth of the memory they read (a D435's band of 35 columns put a hole in every
// row, and the int plane's writes and reads were three quarters of the filling).
struct HolePlanes {
    std::vector<float>& out;
    std::vector<int>& run;
    std::vector<std::uint8_t>& hole;
    int rows, cols;
    std::vector<unsigned char> row_has_hole = std::vector<unsigned char>(static_cast<std::size_t>(rows), 0);
    std::vector<std::uint8_t> column_has_hole = std::vector<std::uint8_t>(static_cast<std::size_t>(cols), 0);
    int filled = 0;  // the holes filled
    static constexpr std::uint8_t kOpen = 1, kFilled = 2;

    std::size_t index(int r, int c) const {
        return static_cast<std::size_t>(r) * static_cast<std::size_t>(cols) + static_cast<std::size_t>(c);
    }
    // A run of `length` holes from `first` (`step` apart in memory) bounded by the readings
    // `before` and `after` takes the farther reading wherever it is the shortest yet.
    void fill_run(std::size_t first, std::size_t step, int length, float before, float after) {
        const float far = std::max(before, after);
        for (int j = 0; j < length; ++j) {
            const std::size_t at = first + static_cast<std::size_t>(j) * step;
            if (hole[at] == kOpen || length < run[at]) {
                filled += hole[at] == kOpen ? 1 : 0;  // its first fill
                hole[at] = kFilled;
                run[at] = length;
                out[at] = far;
            }
        }
    }
};

// Row r's copy from `row` (which may be the copy itself), its holes marked, in one pass: returns
// how many pixels have no reading. Eight at a time where the machine has AVX2
// (kernels::copy_row_marking_holes_avx2), the rest here; without a branch on the reading (holes
// come at random).
int copy_row_marking_holes(const float* row, HolePlanes& p, int r) {
    static_assert(HolePlanes::kOpen == 1, "a hole's byte is its 0 or 1, as the kernel writes it");
    float* o = p.out.data() + p.index(r, 0);
    std::uint8_t* h = p.hole.data() + p.index(r, 0);
    std::uint8_t* column_has_hole = p.column_has_hole.data();
    int holes = 0, c = 0;
#ifdef GRASPFIND_AVX2
    if (avx2_enabled()) c = kernels::copy_row_marking_holes_avx2(row, o, h, column_has_hole, p.cols, holes);
#endif
    for (; c < p.cols; ++c) {
        const int hole = 1 - has_reading(row[c]);
        o[c] = hole ? 0.0f : row[c];
        h[c] = static_cast<std::uint8_t>(hole);  // HolePlanes::kOpen or 0
        column_has_hole[c] |= static_cast<std::uint8_t>(hole);
        holes += hole;
    }
    return holes;
}

// The copy, each hole marked: returns how many pixels have no reading.
int copy_marking_holes(const DepthView& depth, HolePlanes& p) {
    int holes = 0;
    const bool float_rows = depth.type == DepthType::float32 && depth.rows_contiguous();
    for (int r = 0; r < p.rows; ++r) {
        float* copy = p.out.data() + p.index(r, 0);
        if (!float_rows) {
            // The readings as the floats the copy keeps, marked in place: a reading too small for
            // a float is a hole, as in the float rows.
            for (int c = 0; c < p.cols; ++c) copy[c] = static_cast<float>(depth.at(r, c));
        }
        const int row_holes = copy_row_marking_holes(float_rows ? depth.row<float>(r) : copy, p, r);
        p.row_has_hole[static_cast<std::size_t>(r)] = row_holes > 0 ? 1 : 0;
        holes += row_holes;
    }
    return holes;
}

// Whether the 8 bytes from h are all 0 (readings): one load.
bool eight_readings(const std::uint8_t* h) {
    std::uint64_t word;
    std::memcpy(&word, h, sizeof word);
    return word == 0;
}

void fill_row_runs(HolePlanes& p) {
    for (int r = 0; r < p.rows; ++r) {
        if (!p.row_has_hole[static_cast<std::size_t>(r)]) continue;
        const std::uint8_t* h = p.hole.data() + p.index(r, 0);
        for (int c = 0; c < p.cols;) {
            // Readings are skipped 8 at a time: most of a row is readings, and a branch a pixel
            // was most of a noisy frame's filling.
            while (c + 8 <= p.cols && eight_readings(h + c)) c += 8;
            if (c == p.cols) break;  // the skip reached the row's end
            if (h[c] == 0) {
                ++c;
                continue;
            }
            const int start = c;
            while (c < p.cols && h[c] != 0) ++c;
            if (start > 0 && c < p.cols) {  // a run that reaches the border has no far side known
                p.fill_run(p.index(r, start), 1, c - start, p.out[p.index(r, start - 1)], p.out[p.index(r, c)]);
            }
        }
    }
}

// The columns swept row by row, in memory order, each column's open run kept: its first row, -1
// where none is open, -2 before its first reading. Only the columns with a hole are read, in
// chunks of 8 (the others are all readings and change nothing), and in a row without a hole only
// the open runs are closed.
void fill_column_runs(HolePlanes& p) {
    constexpr int kChunk = 8;
    std::vector<int> chunks;  // the first column of each chunk with a hole
    for (int c0 = 0; c0 < p.cols; c0 += kChunk) {
        const auto first = p.column_has_hole.begin() + c0;
        if (std::any_of(first, first + std::min(kChunk, p.cols - c0), [](unsigned char h) { return h != 0; }))
            chunks.push_back(c0);
    }
    std::vector<int> start(static_cast<std::size_t>(p.cols), -2);
    bool settled = false;  // whether every start is -1
    // Pixel (r, c): a hole opens a run where none is open, a reading closes (fills) the open one.
    const auto step = [&](int r, int c, bool hole) {
        int& first = start[static_cast<std::size_t>(c)];
        if (hole) {
            if (first == -1) first = r;
            return;
        }
        if (first >= 0) {
            p.fill_run(p.index(first, c), static_cast<std::size_t>(p.cols), r - first, p.out[p.index(first - 1, c)],
                       p.out[p.index(r, c)]);
        }
        first = -1;
    };
    for (int r = 0; r < p.rows; ++r) {
        const bool has_hole = p.row_has_hole[static_cast<std::size_t>(r)] != 0;
        if (!has_hole && settled) continue;
        const std::uint8_t* h = p.hole.data() + p.index(r, 0);
        for (const int c0 : chunks) {
            const int width = std::min(kChunk, p.cols - c0);
            if (!has_hole) {
                for (int c = c0; c < c0 + width; ++c) step(r, c, false);
                continue;
            }
            // A chunk that changes nothing (a reading where no run is open, a hole where one is
            // or none can be yet) is skipped: most are, and the test is arithmetic on 8 that
            // the compiler vectorises.
            if (width == kChunk) {
                const int* s = start.data() + c0;
                int changes = 0;
                for (int j = 0; j < kChunk; ++j)
                    changes |= static_cast<int>(h[c0 + j] == 0) ^ static_cast<int>(s[j] == -1);
                if (!changes) continue;
            }
            for (int c = c0; c < c0 + width; ++c) step(r, c, h[c] != 0);
        }
        settled = !has_hole;
    }
}

}  // namespace

FilledHoles fill_holes(const DepthView& depth, std::vector<float>& out, HoleScratch& scratch) {
    HolePlanes planes{out, scratch.run, scratch.hole, depth.rows, depth.cols};
    out.resize(planes.index(depth.rows, 0));
    scratch.run.resize(planes.index(depth.rows, 0));
    scratch.hole.resize(planes.index(depth.rows, 0));
    const int holes = copy_marking_holes(depth, planes);
    if (holes == 0) return {};
    fill_row_runs(planes);
    fill_column_runs(planes);
    return {holes, planes.filled};
}

namespace {

// A row's window means blended in: each pixel that has a reading, is away from the edges (keep
// is 0) and has readings in its window takes their mean. `sum` and `count` are the row's padded
// column sums, so a window's are the sums of `side` of them (exact in int32: the units are held
// so that side^2 of them fit); with `full_windows` every window has side^2 readings and `count`
// is not read. kSide is side where it is known when compiling (the inner sum then unrolls and the
// loop over the row vectorises; a running prefix sum, serial, was a third of the smoothing), 0
// where it is not. Arithmetic, not a branch, and restrict pointers, so that the loop vectorises:
// w is 1 where the pixel takes the mean, else 0, and w * mean + (1 - w) * z is then exactly one
// of the two (both finite: n >= 1 where a mean is taken).
template <bool full_windows, int kSide>
void blend_row(float* __restrict row, const std::int32_t* __restrict sum, const std::int32_t* __restrict count,
               const std::uint8_t* __restrict keep, int first, int cols, int side) {
    const int width = kSide > 0 ? kSide : side;
    const auto unit = static_cast<float>(kWindowSumUnitM);
    const float full_scale = unit / static_cast<float>(side * side);
    for (int c = first; c < cols; ++c) {
        std::int32_t window_sum = 0, window_count = 0;
        for (int k = 0; k < width; ++k) {
            window_sum += sum[c + k];
            if constexpr (!full_windows) window_count += count[c + k];
        }
        const auto s = static_cast<float>(window_sum);
        // A full window's mean by a multiply: a division a pixel was half of a noisy frame's
        // smoothing, and most windows are full even in the rows with holes.
        const bool full = full_windows || window_count == side * side;
        const auto n = full_windows ? 1.0f : static_cast<float>(window_count);
        const float z = row[c];
        const float w = static_cast<float>(z > 0.0f) * static_cast<float>(keep[c] == 0) * static_cast<float>(n > 0.5f);
        const float mean = full ? s * full_scale : s * unit / std::max(n, 1.0f);
        row[c] = w * mean + (1.0f - w) * z;
    }
}

template <bool full_windows>
void blend_row(float* row, const std::int32_t* sum, const std::int32_t* count, const std::uint8_t* keep, int cols,
               int side) {
    int first = 0;
#ifdef GRASPFIND_AVX2
    if (avx2_enabled()) {
        first = kernels::blend_row_avx2(row, sum, full_windows ? nullptr : count, keep, cols, side,
                                        static_cast<float>(kWindowSumUnitM));
    }
#endif
    constexpr int kDefaultSide = 2 * kSmoothingRadiusPx + 1;
    if (side == kDefaultSide) {
        blend_row<full_windows, kDefaultSide>(row, sum, count, keep, first, cols, side);
    } else {
        blend_row<full_windows, 0>(row, sum, count, keep, first, cols, side);
    }
}

// The window's column sums moved down a row: the row entering added and the one leaving taken,
// in one pass and without a multiply (SSE2 has no 32-bit one: a sign times the row was a fifth
// of the smoothing).
void move_column_sums(std::int32_t* __restrict sum, std::int32_t* __restrict count,
                      const std::int32_t* __restrict entering, const std::int32_t* __restrict leaving, int cols) {
    int c = 0;
#ifdef GRASPFIND_AVX2
    if (avx2_enabled()) c = kernels::move_column_sums_avx2(sum, count, entering, leaving, cols);
#endif
    for (; c < cols; ++c) {
        sum[c] += entering[c] - leaving[c];
        count[c] += static_cast<std::int32_t>(entering[c] > 0) - static_cast<std::int32_t>(leaving[c] > 0);
    }
}

}  // namespace

void smooth_away_from_edges(std::vector<float>& depth, int rows, int cols, const std::vector<int>& edges, int radius,
                            SmoothingScratch& scratch) {
    const int side = 2 * radius + 1;
    // The band beside the edges, each edge pixel's window marked in runs of `side` bytes: a few
    // thousand edge pixels, where cv::dilate passed over the whole frame (the smoothing of a
    // structured-light qhigh frame 0.90 -> 0.73 ms).
    scratch.near_edge.create(rows, cols);
    scratch.near_edge.setTo(0);
    for (const int e : edges) {
        const int r = e / cols, c = e % cols;
        const int c0 = std::max(c - radius, 0), c1 = std::min(c + radius, cols - 1);
        for (int y = std::max(r - radius, 0); y <= std::min(r + radius, rows - 1); ++y) {
            std::memset(scratch.near_edge.ptr<std::uint8_t>(y) + c0, 255, static_cast<std::size_t>(c1 - c0 + 1));
        }
    }
    // The window sums by hand, not cv::boxFilter: OpenCV sums a float plane through double row
    // sums, and its box filters of the readings and of their count were four fifths of a noisy
    // frame's smoothing. Here the readings are whole units of kWindowSumUnitM, so that a window's
    // sum can run (add the row entering, take the one leaving) exactly, with no float drift; held
    // so that side^2 of them fit an int32 (no camera reads that far). Rounded by adding a half in
    // float (readings are never negative), so that the conversion vectorises.
    const auto most = static_cast<float>(INT32_MAX / (side * side));
    const auto per_metre = static_cast<float>(1.0 / kWindowSumUnitM);
    // The units of the window's rows and of the one leaving, in a ring of side + 1 rows, each row
    // converted as it enters, where a whole frame of them (1.2 MB at 640 x 480) was written and
    // then read back twice, from beyond the cache.
    const int ring_rows = side + 1;
    scratch.units.resize(static_cast<std::size_t>(ring_rows) * static_cast<std::size_t>(cols));
    const float* __restrict z = depth.data();
    // And the rows with a hole counted as they are converted, so that a window of rows without
    // one skips its count.
    scratch.hole_rows_before.resize(static_cast<std::size_t>(rows) + 1);
    scratch.hole_rows_before[0] = 0;
    const auto units_of = [&](int r) {  // row r's units in the ring (r within the frame)
        return scratch.units.data() + static_cast<std::size_t>(r % ring_rows) * static_cast<std::size_t>(cols);
    };
    const auto convert = [&](int r) {
        std::int32_t* __restrict units = units_of(r);
        const float* __restrict row = z + static_cast<std::size_t>(r) * static_cast<std::size_t>(cols);
        int holes = 0, c = 0;
#ifdef GRASPFIND_AVX2
        if (avx2_enabled()) c = kernels::units_row_avx2(row, units, cols, per_metre, most, holes);
#endif
        for (; c < cols; ++c) {
            // A hole, and anything under half a unit or NaN (std::max(0, NaN) is 0), is 0 units,
            // and the count reads the same. No branch, so that it vectorises.
            const float v = std::max(0.0f, std::min(row[c] * per_metre + 0.5f, most));
            units[c] = static_cast<std::int32_t>(v);
            holes += static_cast<int>(v < 1.0f);
        }
        scratch.hole_rows_before[static_cast<std::size_t>(r) + 1] =
            scratch.hole_rows_before[static_cast<std::size_t>(r)] + (holes > 0 ? 1 : 0);
    };
    for (int r = 0; r <= std::min(radius, rows - 1); ++r) convert(r);
    const auto hole_rows = [&](int first, int last) {  // in rows [first, last] clamped to the frame
        return scratch.hole_rows_before[static_cast<std::size_t>(std::min(last, rows - 1)) + 1] -
               scratch.hole_rows_before[static_cast<std::size_t>(std::max(first, 0))];
    };
    // The column sums of the window's rows, clamped to the frame (the border replicated, as
    // BORDER_REPLICATE does), padded by `radius` either side with the end columns' sums.
    const std::size_t padded = static_cast<std::size_t>(cols + 2 * radius);
    scratch.column_sum.assign(padded, 0);
    scratch.column_count.assign(padded, 0);
    std::int32_t* __restrict column_sum = scratch.column_sum.data() + radius;
    std::int32_t* __restrict column_count = scratch.column_count.data() + radius;
    const auto row_of = [&](int r) { return units_of(std::clamp(r, 0, rows - 1)); };
    for (int k = -radius; k <= radius; ++k) {
        const std::int32_t* __restrict row = row_of(k);
        for (int c = 0; c < cols; ++c) {
            column_sum[c] += row[c];  // a hole is 0 and adds nothing
            column_count[c] += static_cast<std::int32_t>(row[c] > 0);
        }
    }
    for (int r = 0; r < rows; ++r) {
        if (r > 0) {
            if (r + radius < rows) convert(r + radius);
            move_column_sums(column_sum, column_count, row_of(r + radius), row_of(r - radius - 1), cols);
        }
        for (int k = 1; k <= radius; ++k) {
            column_sum[-k] = column_sum[0];
            column_count[-k] = column_count[0];
            column_sum[cols - 1 + k] = column_sum[cols - 1];
            column_count[cols - 1 + k] = column_count[cols - 1];
        }
        // In place: the sums read `units`, never the smoothed rows.
        float* row = depth.data() + static_cast<std::size_t>(r) * static_cast<std::size_t>(cols);
        const std::uint8_t* keep = scratch.near_edge.ptr<std::uint8_t>(r);
        const bool full_windows = hole_rows(r - radius, r + radius) == 0;  // every count is side^2
        if (full_windows) {
            blend_row<true>(row, scratch.column_sum.data(), nullptr, keep, cols, side);
        } else {
            blend_row<false>(row, scratch.column_sum.data(), scratch.column_count.data(), keep, cols, side);
        }
    }
}

Config adapted_to_noise(const Config& config, double sigma_m) {
    Config adapted = config;
    if (!(sigma_m > 0.0)) return adapted;
    adapted.edge_threshold = std::max(config.edge_threshold, kEdgeNoiseSigmas * sigma_m);
    adapted.flatness_tolerance_m = std::max(config.flatness_tolerance_m, 4.0 * sigma_m);
    adapted.foreground_min_height_m = std::max(config.foreground_min_height_m, 4.0 * sigma_m);
    return adapted;
}

}  // namespace graspfind
