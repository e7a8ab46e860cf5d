#include "graspfind/objects.hpp"

#include "scenes.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstring>
#include <random>
#include <string>

using namespace graspfind;

namespace {

// The stage as first written: the mask pixel by pixel (the colour test through RgbView::at and
// is_object_color, or the ObjectMask's foreground test), then cv::connectedComponentsWithStats,
// components below min_object_area_px dropped and the rest renumbered in scan order.
// ObjectRegions, asked everywhere, must give exactly these components.
cv::Mat1i reference_labels(const DepthView& depth, const RgbView& rgb, const Config& config) {
    const SupportPlane support = support_plane_for(depth, rgb, std::nullopt, config);
    const ObjectMask foreground(depth, rgb, config, support);
    const bool color = resolved_object_test(config, rgb) == ObjectTest::color;
    cv::Mat1b mask(depth.rows, depth.cols, std::uint8_t{0});
    for (int r = 0; r < depth.rows; ++r)
        for (int c = 0; c < depth.cols; ++c)
            mask(r, c) =
                (color ? is_object_color(rgb.at(r, c, 0), rgb.at(r, c, 1), rgb.at(r, c, 2), config) : foreground(r, c))
                    ? 1
                    : 0;
    cv::Mat1i labels;
    cv::Mat stats, centroids;
    const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
    std::vector<int> renumber(static_cast<std::size_t>(n), 0);
    int count = 0;
    for (int i = 1; i < n; ++i)
        if (stats.at<int>(i, cv::CC_STAT_AREA) >= config.min_object_area_px)
            renumber[static_cast<std::size_t>(i)] = ++count;
    for (int r = 0; r < labels.rows; ++r)
        for (int c = 0; c < labels.cols; ++c) labels(r, c) = renumber[static_cast<std::size_t>(labels(r, c))];
    return labels;
}

// A depth view of any size whose every pixel reads one value (strides 0): the colour test
// reads no depth.
DepthView flat_depth(const float& z, int rows, int cols) {
    return DepthView{&z, rows, cols, 0, 0, DepthType::float32};
}

Config color_config() {
    Config config;
    config.object_test = ObjectTest::color;
    return config;
}

// The scene's RGB as planes (channels a plane apart), as a numpy transpose would give, and a
// view of it.
std::vector<std::uint8_t> planar_rgb(const test::Scene& s) {
    std::vector<std::uint8_t> planar(s.rgb.size());
    const std::size_t plane = static_cast<std::size_t>(s.rows * s.cols);
    for (std::size_t i = 0; i < plane; ++i)
        for (std::size_t k = 0; k < 3; ++k) planar[k * plane + i] = s.rgb[3 * i + k];
    return planar;
}
RgbView planar_view(const std::vector<std::uint8_t>& planar, const test::Scene& s) {
    return RgbView{planar.data(), s.rows, s.cols, s.cols, 1, static_cast<std::ptrdiff_t>(s.rows * s.cols)};
}

}  // namespace

TEST(ColorTest, MatchesIsObjectColorOnEveryRgbColour) {
    // All 2^24 colours: the test the mask asks must be is_object_color's, colour for colour.
    const ColorTest is_object(color_config());
    std::size_t mismatches = 0;
    for (std::uint32_t i = 0; i < std::uint32_t{1} << 24; ++i) {
        const auto r = static_cast<std::uint8_t>(i), g = static_cast<std::uint8_t>(i >> 8),
                   b = static_cast<std::uint8_t>(i >> 16);
        const bool expected = is_object_color(r, g, b, color_config());
        if (is_object(r, g, b) != expected && ++mismatches <= 5) {
            ADD_FAILURE() << "rgb (" << int(r) << ", " << int(g) << ", " << int(b) << "): expected " << expected;
        }
    }
    EXPECT_EQ(mismatches, 0u);
}

namespace {

// Asks `regions` about every pixel, in a shuffled order, and checks the answers against
// reference_labels: the same pixels off the objects, one region per label and one label
// per region, and each region's first pixel the label's first in raster order.
void expect_regions_match_labels(ObjectRegions& regions, const DepthView& depth, const RgbView& rgb,
                                 const Config& config, std::uint32_t seed, const std::string& what) {
    const cv::Mat1i labels = reference_labels(depth, rgb, config);
    double most = 0.0;
    cv::minMaxLoc(labels, nullptr, &most);
    const int count = static_cast<int>(most);
    const SupportPlane support = support_plane_for(depth, rgb, std::nullopt, config);
    regions.reset(depth, rgb, config, support);
    std::vector<int> order(static_cast<std::size_t>(depth.rows * depth.cols));
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
    std::shuffle(order.begin(), order.end(), std::mt19937(seed));
    std::vector<int> label_of_region(order.size() + 1, -1), first_of_label(static_cast<std::size_t>(count) + 1, -1);
    std::size_t mismatches = 0;
    for (const int i : order) {
        const int r = i / depth.cols, c = i % depth.cols;
        const int region = regions.at(r, c), label = labels(r, c);
        int& seen = label_of_region[static_cast<std::size_t>(region)];
        const bool ok = (region == 0) == (label == 0) && (region == 0 || seen == -1 || seen == label);
        if (region != 0) seen = label;
        if (!ok && ++mismatches <= 3) ADD_FAILURE() << what << ": pixel (" << r << ", " << c << ")";
    }
    EXPECT_EQ(mismatches, 0u) << what;
    for (int i = static_cast<int>(order.size()) - 1; i >= 0; --i) {
        const int label = labels(i / depth.cols, i % depth.cols);
        if (label != 0) first_of_label[static_cast<std::size_t>(label)] = i;
    }
    std::vector<int> labels_seen;
    for (std::size_t region = 1; region < label_of_region.size(); ++region) {
        const int label = label_of_region[region];
        if (label <= 0) continue;
        labels_seen.push_back(label);
        EXPECT_EQ(regions.first_pixel(static_cast<int>(region)), first_of_label[static_cast<std::size_t>(label)])
            << what << ": region " << region;
    }
    std::sort(labels_seen.begin(), labels_seen.end());
    EXPECT_EQ(std::adjacent_find(labels_seen.begin(), labels_seen.end()), labels_seen.end()) << what;
    EXPECT_EQ(labels_seen.size(), static_cast<std::size_t>(count)) << what;
}

// Blobs of random colours (and of every shape the grid leaves, borders included) on grey; with
// `flat`, a few colours only, so rows hold runs of one colour (a flood marks those unasked).
std::vector<std::uint8_t> blob_rgb(int rows, int cols, std::uint32_t seed, bool flat = false) {
    std::mt19937 rng(seed);
    const std::uint8_t palette[4][3] = {{220, 40, 40}, {230, 60, 20}, {100, 104, 100}, {101, 104, 100}};
    std::vector<std::uint8_t> rgb(static_cast<std::size_t>(rows * cols * 3));
    for (int r = 0; r < rows; ++r) {
        for (int c = 0; c < cols; ++c) {
            const bool blob = ((r / 6) * 7 + (c / 5) * 3) % 5 < 2 || (r * c) % 97 == 0;
            std::uint8_t* pixel = rgb.data() + static_cast<std::size_t>((r * cols + c) * 3);
            if (flat) {
                const std::uint8_t* colour = palette[blob ? (c / 9) % 2 : 2 + r % 2];
                std::copy(colour, colour + 3, pixel);
                continue;
            }
            for (int k = 0; k < 3; ++k)
                pixel[k] =
                    static_cast<std::uint8_t>(blob ? (k == 0 ? 200 + rng() % 56 : rng() % 120) : 100 + rng() % 8);
        }
    }
    return rgb;
}

}  // namespace

TEST(ObjectRegions, AskedEverywhereTheyAreTheReferenceComponents) {
    const int rows = 90, cols = 130;
    const float z = 0.5f;
    ObjectRegions regions;  // one for every frame: each reset must forget the last
    for (const std::uint32_t seed : {1u, 2u, 3u}) {
        const auto rgb = blob_rgb(rows, cols, seed, seed == 3u);
        for (const int area : {1, 30, 400}) {
            Config config = color_config();
            config.min_object_area_px = area;
            // A new colour test on some frames: the kept one must not outlive its config.
            if (area == 30) config.object_hues = {{330.0, 20.0}};
            if (area == 400) config.min_saturation = 0.8;
            expect_regions_match_labels(regions, flat_depth(z, rows, cols), view_of(rgb, rows, cols), config, seed,
                                        "seed " + std::to_string(seed) + " area " + std::to_string(area));
        }
    }
}

TEST(ObjectRegions, MatchTheReferenceOnAStridedRgbViewAndInDepthOnlyScenes) {
    test::Scene s;
    s.tilt_du = 2e-4;
    s.boxes = {{40, 40, 30, 30, 0.2}, {110, 70, 25, 40, 0.0, 0.05, 200, 30, 30}, {80, 100, 4, 4}, {0, 60, 20, 20}};
    s.render();
    const std::vector<std::uint8_t> planar = planar_rgb(s);
    const RgbView view = planar_view(planar, s);
    ObjectRegions regions;
    expect_regions_match_labels(regions, s.depth_view(), view, color_config(), 3, "planar rgb");
    expect_regions_match_labels(regions, s.depth_view(), RgbView{}, Config{}, 4, "depth only");
}

TEST(ObjectRegions, ANewFrameSizeStartsAfresh) {
    ObjectRegions regions;
    const float z = 0.5f;
    const Config config = color_config();
    const auto small = blob_rgb(20, 30, 5), large = blob_rgb(40, 50, 6);
    expect_regions_match_labels(regions, flat_depth(z, 20, 30), view_of(small, 20, 30), config, 5, "small");
    expect_regions_match_labels(regions, flat_depth(z, 40, 50), view_of(large, 40, 50), config, 6, "large");
    expect_regions_match_labels(regions, flat_depth(z, 20, 30), view_of(small, 20, 30), config, 7, "small again");
}

TEST(ObjectRegions, MatchTheReferenceForOtherThresholdsAndHues) {
    // Random colours in blobs, thresholds off the defaults and ranges whose bounds are hues
    // that integer colours hit exactly (15, 30, 60 degrees) or nearly.
    std::mt19937 rng(7);
    const int rows = 120, cols = 160;
    std::vector<std::uint8_t> rgb(static_cast<std::size_t>(rows * cols * 3));
    for (int r = 0; r < rows; ++r) {
        for (int c = 0; c < cols; ++c) {
            const bool blob = ((r / 12) * 7 + (c / 9) * 3) % 5 < 2;
            for (int k = 0; k < 3; ++k)
                rgb[static_cast<std::size_t>((r * cols + c) * 3 + k)] =
                    static_cast<std::uint8_t>(blob ? rng() % 256 : 100 + rng() % 8);
        }
    }
    const float z = 0.5f;
    const std::vector<std::vector<HueRange>> hues = {{{345.0, 15.0}, {15.0, 40.0}, {40.0, 70.0}},
                                                     {{330.0, 30.0}},
                                                     {{60.0, 180.0}, {200.0, 200.0}},
                                                     {{14.999999, 15.000001}, {100.0 / 3.0, 300.0}},
                                                     {{0.0, 360.0}}};
    ObjectRegions regions;
    for (std::size_t h = 0; h < hues.size(); ++h) {
        for (const double saturation : {0.0, 0.35, 0.5, 1.0}) {
            for (const double value : {0.0, 0.15, 0.6}) {
                for (const int area : {1, 30}) {
                    Config config = color_config();
                    config.object_hues = hues[h];
                    config.min_saturation = saturation;
                    config.min_value = value;
                    config.min_object_area_px = area;
                    expect_regions_match_labels(regions, flat_depth(z, rows, cols), view_of(rgb, rows, cols), config,
                                                static_cast<std::uint32_t>(h),
                                                "hues " + std::to_string(h) + " saturation " +
                                                    std::to_string(saturation) + " value " + std::to_string(value) +
                                                    " area " + std::to_string(area));
                }
            }
        }
    }
}

namespace {

// The regions of a scene under the foreground test, asked at the given pixels (u, v) in that order.
std::vector<int> regions_at(const test::Scene& s, const std::vector<std::pair<int, int>>& pixels,
                            const Config& config = Config{}) {
    const DepthView depth = s.depth_view();
    const RgbView no_rgb;
    const SupportPlane table = fit_support_plane(depth, config.foreground_min_height_m / 2.0);
    ObjectRegions regions;
    regions.reset(depth, no_rgb, config, table);
    std::vector<int> out;
    for (const auto& [u, v] : pixels) out.push_back(regions.at(v, u));
    return out;
}

}  // namespace

// Touching boxes, 3 and 6 cm tall, form one component of the foreground mask, but a 3 cm step
// between them: two objects, whichever is asked first. Two of one height stay one region, as a
// hole between them (or in one) does not split it.
TEST(ObjectRegions, SplitTouchingObjectsAtTheDepthStepBetweenThem) {
    test::Scene s;
    s.boxes = {{100, 60, 40, 40, 0.0, 0.06}, {60, 60, 40, 40, 0.0, 0.03}};  // the first drawn on the seam, u 80
    s.render();
    for (const bool low_first : {true, false}) {
        const auto r = low_first ? regions_at(s, {{60, 60}, {100, 60}, {79, 60}, {80, 60}})
                                 : regions_at(s, {{100, 60}, {60, 60}, {80, 60}, {79, 60}});
        const int low = low_first ? r[0] : r[1], high = low_first ? r[1] : r[0];
        ASSERT_GT(low, 0);
        ASSERT_GT(high, 0);
        EXPECT_NE(low, high);
        EXPECT_EQ(low_first ? r[2] : r[3], low);   // u 79: the low box's last column
        EXPECT_EQ(low_first ? r[3] : r[2], high);  // u 80: the high box's first
    }
    test::Scene same = s;
    same.boxes[0].height_m = 0.03;
    same.render();
    same.depth[static_cast<std::size_t>(60 * same.cols + 80)] = 0.0f;  // a hole on the seam
    const auto r = regions_at(same, {{60, 60}, {100, 60}});
    EXPECT_GT(r[0], 0);
    EXPECT_EQ(r[0], r[1]);
}

// The pieces keep min_object_area_px: a small box on a large one is dropped, not joined.
TEST(ObjectRegions, APieceSmallerThanAnObjectIsNone) {
    test::Scene s;
    s.boxes = {{80, 60, 4, 4, 0.0, 0.07}, {80, 60, 80, 60, 0.0, 0.03}};  // the first drawn where they overlap
    s.render();
    Config config;
    config.min_object_area_px = 30;
    const auto r = regions_at(s, {{80, 60}, {60, 50}}, config);
    EXPECT_EQ(r[0], 0);  // on the 4 x 4 top: 25 px
    EXPECT_GT(r[1], 0);
}

// Ten touching boxes in a row, 3 and 6 cm tall in turn: 400 px across, larger than an object
// (max_object_size_px 360), but each piece no larger than one. A pile, split into its ten.
TEST(ObjectRegions, SplitAPileLargerThanAnObjectWhoseEveryPieceIsNoLarger) {
    test::Scene s;
    s.cols = 440;
    for (int k = 0; k < 10; ++k) s.boxes.push_back({40.0 + 40 * k, 60, 40, 40, 0.0, k % 2 ? 0.06 : 0.03});
    s.render();
    std::vector<std::pair<int, int>> centres;
    for (const test::Box& b : s.boxes) centres.push_back({static_cast<int>(b.u), static_cast<int>(b.v)});
    std::vector<int> r = regions_at(s, centres);
    ASSERT_EQ(std::count(r.begin(), r.end(), 0), 0);
    std::sort(r.begin(), r.end());
    EXPECT_EQ(std::unique(r.begin(), r.end()), r.end());  // ten regions
}
