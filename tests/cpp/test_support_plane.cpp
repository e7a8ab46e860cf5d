// The support rule (fit_support_plane) and containers split by their own floor (ObjectRegions),
// on depth built here: a table with boxes, a bin on a table, a bin's floor hidden by its objects.
#include "graspfind/objects.hpp"
#include "graspfind/pipeline.hpp"
#include "graspfind/support_plane.hpp"

#include "scenes.hpp"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>
#include <vector>

using namespace graspfind;
using graspfind::test::Box;
using graspfind::test::Scene;

namespace {

// A depth image from a function of the pixel (u, v): metres, seen straight down.
struct Frame {
    int rows = 0, cols = 0;
    std::vector<float> depth;
    Frame(int r, int c, const std::function<double(int, int)>& z) : rows(r), cols(c) {
        for (int v = 0; v < rows; ++v)
            for (int u = 0; u < cols; ++u) depth.push_back(static_cast<float>(z(u, v)));
    }
    DepthView view() const { return view_of(depth, rows, cols); }
};

bool inside(int u, int v, int u0, int v0, int u1, int v1) {
    return u >= u0 && u < u1 && v >= v0 && v < v1;
}

constexpr double kTableM = 0.6;

// A bin on the table at 0.6 m, seen from above with fx = 500 (1.2 mm a pixel): its floor 2 cm
// above the table (4 fit tolerances: see the README on a floor only 2 above), walls 9 cm high and 8 px thick around an
// inside of 300 x 200 px (36 x 24 cm, 0.45 m across with the walls: a fixture), and three 40 px boxes, 4 cm high, on
// its floor, clear of the walls and of each other.
// Or with its floor `floor_m` above the table at its middle column and tilted by `tilt_rad` about
// the image's v axis (a plane: inverse depth affine in u), the boxes' tops following it.
struct BinOnTable {
    static constexpr double kFloorM = 0.02;
    static constexpr int kU0 = 30, kV0 = 30, kInnerU = 300, kInnerV = 200, kWallPx = 8;
    static constexpr double kFx = 500.0;
    double floor_m = kFloorM, tilt_rad = 0.0;
    std::vector<Box> boxes{Box{100, 90, 40, 40}, Box{220, 110, 40, 40}, Box{170, 190, 40, 40}};
    Frame frame{280, 380, [this](int u, int v) { return depth(u, v); }};

    BinOnTable() = default;
    BinOnTable(double floor_above_m, double tilt) : floor_m(floor_above_m), tilt_rad(tilt) {}

    double floor_depth(int u) const {
        const double z0 = kTableM - floor_m, middle = kU0 + kWallPx + kInnerU / 2.0;
        return 1.0 / (1.0 / z0 + std::tan(tilt_rad) / (kFx * z0) * (u - middle));
    }
    double depth(int u, int v) const {
        const int ui = u - kU0 - kWallPx, vi = v - kV0 - kWallPx;
        if (!inside(u, v, kU0, kV0, kU0 + kInnerU + 2 * kWallPx, kV0 + kInnerV + 2 * kWallPx)) return kTableM;
        if (!inside(ui, vi, 0, 0, kInnerU, kInnerV)) return kTableM - 0.09;  // the rims
        for (const Box& b : boxes)
            if (Scene::inside(b, u, v)) return floor_depth(u) - b.height_m;
        return floor_depth(u);
    }
    bool on_wall(int u, int v) const { return depth(u, v) < kTableM - 0.085; }
    Camera camera() const { return Camera{kFx, kFx, (frame.cols - 1) / 2.0, (frame.rows - 1) / 2.0}; }
};

// A bin's frame split into regions as find_grasp splits it. The views, the config and the plane
// are members, not temporaries: the regions keep references to them.
struct BinRegions {
    explicit BinRegions(const BinOnTable& bin)
        : depth(bin.frame.view()), table(fit_support_plane(depth, config.foreground_min_height_m / 2.0)) {
        objects.reset(depth, rgb, config, table, bin.camera());
    }
    DepthView depth;
    RgbView rgb;
    Config config;
    SupportPlane table;
    ObjectRegions objects;
};

int box_at(const std::vector<Box>& boxes, double u, double v) {
    for (std::size_t i = 0; i < boxes.size(); ++i)
        if (Scene::inside(boxes[i], u, v)) return static_cast<int>(i);
    return -1;
}

// Asks `objects` about every pixel (as a whole-image labelling would) and returns the labels.
std::vector<int> labels(ObjectRegions& objects, int rows, int cols) {
    std::vector<int> out;
    for (int r = 0; r < rows; ++r)
        for (int c = 0; c < cols; ++c) out.push_back(objects.at(r, c));
    return out;
}

}  // namespace

TEST(FitSupportPlane, FindsTheTableExactlyUnderBoxes) {
    // A tilted table: 1/z affine in the pixel, as any plane is under a pinhole camera.
    const auto table = [](int u, int v) { return 1.0 / (1.0 / kTableM + 2e-4 * u - 1e-4 * v); };
    const Box a{40, 40, 30, 30}, b{110, 70, 30, 30, 0.5};
    const Frame frame(120, 160, [&](int u, int v) {
        return Scene::inside(a, u, v) || Scene::inside(b, u, v) ? table(u, v) - 0.05 : table(u, v);
    });
    const SupportPlane plane = fit_support_plane(frame.view(), 0.005);
    ASSERT_TRUE(plane.found);
    for (const auto& [u, v] : {std::pair{5, 5}, std::pair{150, 110}, std::pair{40, 40}})
        EXPECT_NEAR(plane.depth_at(u, v), table(u, v), 1e-6);
}

// A bin's floor that its objects hide: in a grid of 40 px cells, one in five shows the floor and
// the others hold a box of one of three heights. The floor has a fifth of the samples, short of
// the quarter of all that a support once had to hold, and each height's tops have more; but each
// has the floor behind it (and the taller, the lower tops too).
TEST(FitSupportPlane, TakesABinsFloorThatItsObjectsMostlyHide) {
    const auto floor_cell = [](int i, int j) { return (i + 2 * j) % 5 == 0; };
    const auto z = [&](int u, int v) {
        const int i = u / 40, j = v / 40;
        return floor_cell(i, j) ? 0.7 : 0.7 - 0.03 * (1 + (i * 7 + j * 3) % 3);
    };
    const Frame frame(240, 400, z);
    int floor = 0;
    for (const float d : frame.depth) floor += d == 0.7f ? 1 : 0;
    ASSERT_LT(floor, static_cast<int>(frame.depth.size()) / 4);
    const SupportPlane plane = fit_support_plane(frame.view(), 0.005);
    ASSERT_TRUE(plane.found);
    for (const auto& [u, v] : {std::pair{10, 10}, std::pair{390, 230}, std::pair{200, 5}})
        EXPECT_NEAR(plane.depth_at(u, v), 0.7, 1e-6);
}

// A plateau (a large box's top) holds more samples than the table beside it, but the table lies
// behind it: the plateau is not the support, the table is.
TEST(FitSupportPlane, RejectsAPlaneWithMoreThanHalfAsMuchBehindItAsOnIt) {
    const Frame frame(200, 300, [](int u, int) { return u < 170 ? 0.55 : 0.6; });
    const SupportPlane plane = fit_support_plane(frame.view(), 0.005);
    ASSERT_TRUE(plane.found);
    EXPECT_NEAR(plane.depth_at(250, 100), 0.6, 1e-6);
}

// A plane steep to the camera (a near wall's outer face, seen from the side) over most of the
// grid, nearer than a frontal plane (a floor) beside it: the wall holds more samples, has nothing
// behind it, and is the support. Admitting only planes within 10 degrees of frontal, the floor is.
TEST(FitSupportPlane, TakesOnlyAPlaneItAdmitsForTheSupport) {
    constexpr int kRows = 200, kCols = 300, kFloorFrom = 210;
    const Frame frame(kRows, kCols,
                      [](int u, int) { return u < kFloorFrom ? 1.0 / (1.0 / 0.6 + 0.02 * (kFloorFrom - u)) : 0.6; });
    const Camera camera{500.0, 500.0, (kCols - 1) / 2.0, (kRows - 1) / 2.0};
    const Eigen::Vector3d frontal(0.0, 0.0, 1.0);
    const auto tilt_of = [&](const SupportPlane& p) { return std::acos(std::abs(p.normal(camera)->dot(frontal))); };
    const SupportPlane any = fit_support_plane(frame.view(), 0.005);
    ASSERT_TRUE(any.found);
    EXPECT_GT(tilt_of(any), 30.0 * M_PI / 180.0);  // the wall
    const SupportPlane floor = fit_support_plane(frame.view(), 0.005, [&](const SupportPlane& p) {
        return p.normal(camera) && tilt_of(p) <= 10.0 * M_PI / 180.0;
    });
    ASSERT_TRUE(floor.found);
    EXPECT_NEAR(floor.depth_at(250, 100), 0.6, 1e-6);
}

TEST(FitSupportPlane, FindsNoneInFewerThanThreeSamples) {
    EXPECT_FALSE(fit_support_plane(std::vector<PlaneSample>{{1, 1, 2, 0.5}, {5, 1, 2, 0.5}}, 4, 0.005).found);
}

// Samples on fit_support_plane's grid (step 10 px, frontal camera) of depth z(u, v).
std::vector<PlaneSample> grid_samples(int rows, int cols, const std::function<double(int, int)>& z) {
    std::vector<PlaneSample> samples;
    for (int v = 5; v < rows; v += 10) {
        for (int u = 5; u < cols; u += 10) {
            const double d = z(u, v);
            samples.push_back({static_cast<double>(u), static_cast<double>(v), 1.0 / d, d});
        }
    }
    return samples;
}

// A bin's floor seen past its near wall from a low camera shows on a few of its samples: here 4 x 3
// of 300 (4%), the rest walls and objects at heights of 3-40 cm in front of it. A draw of three
// anywhere comes up on it once in 15,600, and fit_support_plane (admitting planes within 10
// degrees of the table) misses it here; a plane through each sample at the table's normal finds
// it, at the table's tilt.
TEST(FitParallelPlane, FindsAFloorThatShowsOnAFewPercentOfTheSamples) {
    const SupportPlane table{2e-4, -1e-4, 1.0 / kTableM - 0.02, true};  // tilted: the floor follows it
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> height(0.03, 0.4);
    std::vector<double> in_front(300);
    for (double& h : in_front) h = height(rng);
    const auto z = [&](int u, int v) {
        const double floor = table.depth_at(u, v) - 0.01;
        const bool on_floor = u >= 100 && u < 140 && v >= 60 && v < 90;
        return on_floor ? floor : floor - in_front[static_cast<std::size_t>((v / 10) * 20 + u / 10)];
    };
    const std::vector<PlaneSample> samples = grid_samples(150, 200, z);
    ASSERT_EQ(samples.size(), 300u);
    const SupportPlane floor = fit_parallel_plane(samples, 10, table, 0.005);
    ASSERT_TRUE(floor.found);
    for (const auto& [u, v] : {std::pair{5, 5}, std::pair{115, 75}, std::pair{195, 145}})
        EXPECT_NEAR(floor.depth_at(u, v), table.depth_at(u, v) - 0.01, 1e-4) << u << ", " << v;
}

// A line of samples at one height, in front of nothing (a seam between two tables, the foot of a
// box's face seen from the side), lies on a plane parallel to the table but is no surface: its
// samples do not spread off the line, and it is no floor. A patch of 2 x 2 samples beside it is.
TEST(FitParallelPlane, TakesNoLineOfSamplesAtOneHeightForAFloor) {
    const SupportPlane table{0.0, 0.0, 1.0 / kTableM, true};
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> height(0.03, 0.3);  // no band of them holds as many as a line
    std::vector<double> in_front(200);
    for (double& h : in_front) h = height(rng);
    const std::function<bool(int, int)> lines[] = {[](int u, int v) { return u == v; },
                                                   [](int u, int v) { return u >= 20 && u < 180 && v < 10; }};
    for (const auto& on_line : lines) {
        for (const bool with_patch : {false, true}) {
            const auto z = [&](int u, int v) {
                if (on_line(u, v)) return kTableM - 0.02;
                if (with_patch && u >= 140 && u < 160 && v >= 20 && v < 40) return kTableM - 0.01;
                return kTableM - in_front[static_cast<std::size_t>((v / 10) * 20 + u / 10)];  // in front of both
            };
            const SupportPlane floor = fit_parallel_plane(grid_samples(100, 200, z), 10, table, 0.005);
            EXPECT_EQ(floor.found, with_patch);
            if (with_patch && floor.found) {
                EXPECT_NEAR(floor.depth_at(150, 30), kTableM - 0.01, 1e-6);
            }
        }
    }
}

// A box's foot seen from the side, an L along two faces at one height, spreads off a line, but all
// of it lies on the region's outline: with those samples not interior it is no floor; flagged
// interior, it is taken. The flags are one a sample.
TEST(FitParallelPlane, TakesAFloorOnlyWithThreeInteriorInliers) {
    const SupportPlane table{0.0, 0.0, 1.0 / kTableM, true};
    const auto on_foot = [](int u, int v) { return (v == 45 && u >= 45 && u < 150) || (u == 145 && v >= 45); };
    const auto z = [&](int u, int v) { return on_foot(u, v) ? kTableM - 0.01 : kTableM - 0.05 - 0.002 * (u / 10); };
    const std::vector<PlaneSample> samples = grid_samples(100, 200, z);
    std::vector<bool> interior(samples.size());
    for (std::size_t i = 0; i < samples.size(); ++i) {
        interior[i] = !on_foot(static_cast<int>(samples[i].u), static_cast<int>(samples[i].v));
    }
    EXPECT_FALSE(fit_parallel_plane(samples, 10, table, 0.001, {}, interior).found);
    const SupportPlane foot = fit_parallel_plane(samples, 10, table, 0.001);
    ASSERT_TRUE(foot.found);
    EXPECT_NEAR(foot.depth_at(45, 45), kTableM - 0.01, 1e-6);
    EXPECT_THROW(fit_parallel_plane(samples, 10, table, 0.001, {}, std::vector<bool>(3, true)), std::invalid_argument);
}

TEST(FitParallelPlane, FindsNoneWithoutAReference) {
    const auto samples = grid_samples(40, 40, [](int, int) { return kTableM; });
    EXPECT_FALSE(fit_parallel_plane(samples, 10, SupportPlane{}, 0.005).found);
    EXPECT_TRUE(fit_parallel_plane(samples, 10, SupportPlane{0.0, 0.0, 1.0 / kTableM, true}, 0.005).found);
}

// The bin, its walls and its boxes stand in front of the table as one region larger than an object.
// Split by its floor, the boxes are objects and the walls fixtures.
TEST(ObjectRegions, SplitABinOnTheTableByItsFloorIntoItsObjectsAndItsWalls) {
    const BinOnTable bin;
    const DepthView depth = bin.frame.view();
    const Config config;
    const SupportPlane table = fit_support_plane(depth, config.foreground_min_height_m / 2.0);
    ASSERT_TRUE(table.found);
    EXPECT_NEAR(table.depth_at(5, 5), kTableM, 1e-6);
    const RgbView no_rgb;  // the regions keep references to the views: they must outlive the questions
    ObjectRegions objects;
    objects.reset(depth, no_rgb, config, table, bin.camera());
    const std::vector<int> l = labels(objects, bin.frame.rows, bin.frame.cols);
    std::vector<int> box_region(bin.boxes.size(), 0);
    for (int v = 0; v < bin.frame.rows; ++v) {
        for (int u = 0; u < bin.frame.cols; ++u) {
            const int region = l[static_cast<std::size_t>(v * bin.frame.cols + u)];
            const int box = box_at(bin.boxes, u, v);
            if (box >= 0) {
                ASSERT_GT(region, 0) << u << ", " << v;
                EXPECT_FALSE(objects.fixture(region));
                if (box_region[static_cast<std::size_t>(box)] == 0) box_region[static_cast<std::size_t>(box)] = region;
                EXPECT_EQ(region, box_region[static_cast<std::size_t>(box)]);
            } else if (bin.on_wall(u, v)) {
                ASSERT_GT(region, 0);
                EXPECT_TRUE(objects.fixture(region)) << u << ", " << v;
            } else {
                EXPECT_EQ(region, 0) << u << ", " << v;  // the table and the bin's floor
            }
        }
    }
    EXPECT_NE(box_region[0], box_region[1]);
    EXPECT_NE(box_region[1], box_region[2]);
}

// The same bin with the image cut through it (its left 250 of 380 columns): the region runs off the
// image, so its outline goes on beyond the frame and what it encloses is not known. It is no
// container: its floor is not taken off the objects, nor its walls made fixtures; it is split at its
// steps as any region. (A ring of walls around a bin's floor that is the frame's support, on the ARC
// frames, passed for a container whose "floor" was the walls' feet, and pieces of the structure
// beyond the walls passed for its contents.)
TEST(ObjectRegions, ARegionThatRunsOffTheImageIsNoContainer) {
    const BinOnTable bin;
    constexpr int kCols = 250;
    const Frame cut(bin.frame.rows, kCols, [&](int u, int v) { return bin.depth(u, v); });
    const DepthView depth = cut.view();
    Config config;
    config.max_object_size_m = 0.3;  // what is left of the bin is 0.38 m across: larger than an object
    const SupportPlane table = fit_support_plane(depth, config.foreground_min_height_m / 2.0);
    ASSERT_TRUE(table.found);
    const RgbView no_rgb;
    ObjectRegions objects;
    objects.reset(depth, no_rgb, config, table, bin.camera());
    const Box& b = bin.boxes[0];
    const int box = objects.at(static_cast<int>(b.v), static_cast<int>(b.u));
    const int wall = objects.at(BinOnTable::kV0 + 2, BinOnTable::kU0 + 100);
    ASSERT_GT(box, 0);
    ASSERT_GT(wall, 0);
    EXPECT_FALSE(objects.fixture(wall));
    EXPECT_GT(objects.at(BinOnTable::kV0 + 60, BinOnTable::kU0 + 30), 0);  // its floor
}

// A floor as high as foreground_min_height_m above the table (the simulated bins': 10 mm) under a
// sensor's noise: half of its pixels fall behind the foreground threshold, out of the mask, in a
// speckle enclosed by the walls. Those holes are not the outside, so the bin is still a container
// and is split as the clean one is: each box an object of its own, the walls fixtures.
TEST(ObjectRegions, SplitABinWhoseFloorASensorsNoiseDropsHalfOutOfTheMask) {
    BinOnTable bin;
    std::mt19937 rng(2);
    std::bernoulli_distribution dropped(0.5);
    for (int v = 0; v < bin.frame.rows; ++v) {
        for (int u = 0; u < bin.frame.cols; ++u) {
            float& z = bin.frame.depth[static_cast<std::size_t>(v * bin.frame.cols + u)];
            if (std::abs(z - bin.floor_depth(u)) < 1e-6 && dropped(rng)) z = static_cast<float>(kTableM);
        }
    }
    BinRegions regions(bin);
    ASSERT_TRUE(regions.table.found);
    ObjectRegions& objects = regions.objects;
    std::vector<int> box_region;
    for (const Box& b : bin.boxes) {
        const int region = objects.at(static_cast<int>(b.v), static_cast<int>(b.u));
        ASSERT_GT(region, 0);
        EXPECT_FALSE(objects.fixture(region));
        EXPECT_FALSE(objects.larger_than_an_object(region, kTableM));
        box_region.push_back(region);
    }
    EXPECT_NE(box_region[0], box_region[1]);
    EXPECT_NE(box_region[1], box_region[2]);
    const int wall = objects.at(BinOnTable::kV0 + 2, BinOnTable::kU0 + 100);
    ASSERT_GT(wall, 0);
    EXPECT_TRUE(objects.fixture(wall));
}

// A sensor that inpaints its holes fills the shadow beside the left wall with a ramp from the rim
// down to the table: 0.58, 0.56, 0.54 and 0.52 m over the four columns before it, 20 mm steps
// between neighbours. On the floor plan the ramp's outer pixels lie 2.7 cm out from the rim's outer
// edge (their depths near the table's, their columns past the wall), so measured from them the rim
// was contents, an object. The outline runs across those steps to the rim: it is wall, a fixture.
TEST(ObjectRegions, AWallBesideAnInpaintedRampIsStillAWall) {
    BinOnTable bin;
    for (int v = BinOnTable::kV0; v < BinOnTable::kV0 + BinOnTable::kInnerV + 2 * BinOnTable::kWallPx; ++v) {
        for (int k = 1; k <= 4; ++k) {
            bin.frame.depth[static_cast<std::size_t>(v * bin.frame.cols + BinOnTable::kU0 - k)] =
                static_cast<float>(0.5 + 0.02 * k);
        }
    }
    BinRegions regions(bin);
    ASSERT_TRUE(regions.table.found);
    ObjectRegions& objects = regions.objects;
    const int rim = objects.at(BinOnTable::kV0 + 100, BinOnTable::kU0 + 3);
    ASSERT_GT(rim, 0);
    EXPECT_TRUE(objects.fixture(rim));
    for (const Box& b : bin.boxes) {
        const int region = objects.at(static_cast<int>(b.v), static_cast<int>(b.u));
        ASSERT_GT(region, 0);
        EXPECT_FALSE(objects.fixture(region));
    }
}

// A bar leaning out over the bin's left wall (a bottle on its rim), 2 cm over the rim and on out
// over the table, and a small box on the floor against its side. The bar's part over the table
// touches the outside, so it is on the outline; the outline goes on across depth steps only
// towards the camera, and nothing is nearer than the bar. With a chain across steps either way
// (from the bar to the rim, the floor beside it and on along the silhouettes), the box was wall.
TEST(ObjectRegions, ABoxBesideABarLeaningOverTheRimIsNoWall) {
    BinOnTable bin;
    bin.boxes = {Box{170, 190, 40, 40}, Box{100, 172, 24, 24}};  // the second touches the bar
    constexpr int kBarV0 = 140, kBarV1 = 160, kBarU0 = 12, kBarU1 = 200;
    for (int v = kBarV0; v < kBarV1; ++v) {
        for (int u = kBarU0; u < kBarU1; ++u) bin.frame.depth[static_cast<std::size_t>(v * bin.frame.cols + u)] = 0.49f;
    }
    for (int v = 160; v < 184; ++v) {  // the box's top, against the bar (ends at v = 160)
        for (int u = 88; u < 112; ++u) {
            bin.frame.depth[static_cast<std::size_t>(v * bin.frame.cols + u)] =
                static_cast<float>(bin.floor_depth(u) - 0.04);
        }
    }
    BinRegions regions(bin);
    ASSERT_TRUE(regions.table.found);
    ObjectRegions& objects = regions.objects;
    const int box = objects.at(172, 100);
    ASSERT_GT(box, 0);
    EXPECT_FALSE(objects.fixture(box));
    const int far_box = objects.at(190, 170);
    ASSERT_GT(far_box, 0);
    EXPECT_FALSE(objects.fixture(far_box));
    EXPECT_NE(box, far_box);
    const int rim = objects.at(100, BinOnTable::kU0 + 3);
    ASSERT_GT(rim, 0);
    EXPECT_TRUE(objects.fixture(rim));
}

// A container rests on the table, so its floor lies parallel to it but for a few degrees. A plane
// tilted further inside walls (here 15 degrees) is no floor: the region stays whole, its boxes
// with its walls, a fixture by its size. At 5 degrees it is still split. (Objects up to 30 cm
// here: the raised floor makes the bin smaller in 3-D than the default 40 cm, and a region no larger
// than an object is never a container.)
TEST(ObjectRegions, TakeNoPlaneTiltedFromTheTableForAContainersFloor) {
    Config config;
    config.max_object_size_m = 0.3;
    const RgbView no_rgb;
    for (const double degrees : {5.0, 15.0}) {
        const BinOnTable bin(0.06, degrees * M_PI / 180.0);
        const DepthView depth = bin.frame.view();
        const SupportPlane table = fit_support_plane(depth, config.foreground_min_height_m / 2.0);
        ASSERT_TRUE(table.found);
        ASSERT_NEAR(table.depth_at(5, 5), kTableM, 1e-6);
        ObjectRegions objects;
        objects.reset(depth, no_rgb, config, table, bin.camera());
        const Box& b = bin.boxes[0];
        const int box = objects.at(static_cast<int>(b.v), static_cast<int>(b.u));
        const int wall = objects.at(BinOnTable::kV0 + 2, BinOnTable::kU0 + 100);
        const bool a_floor = degrees < 10.0;  // within objects.cpp's kFloorTiltRad
        ASSERT_GT(box, 0) << degrees;
        ASSERT_GT(wall, 0) << degrees;
        EXPECT_TRUE(objects.fixture(wall) || objects.larger_than_an_object(wall, kTableM)) << degrees;
        if (a_floor) {
            EXPECT_NE(box, wall);
            EXPECT_FALSE(objects.fixture(box));
            EXPECT_FALSE(objects.larger_than_an_object(box, kTableM));
        } else {
            EXPECT_EQ(box, wall);
        }
        // The floor is off the objects (the container's) or on the one region (no container).
        EXPECT_EQ(objects.at(BinOnTable::kV0 + 60, BinOnTable::kU0 + 30) == 0, a_floor) << degrees;
    }
}

TEST(FindGrasp, GraspsEveryBoxInABinAndNoWall) {
    const BinOnTable bin;
    Workspace workspace;
    Explanation why;
    const auto grasps = find_grasp(bin.frame.view(), RgbView{}, bin.camera(), Config{}, 12, workspace, &why);
    std::vector<int> per_box(bin.boxes.size(), 0);
    for (const Grasp& g : grasps) {
        const int box = box_at(bin.boxes, g.center.x(), g.center.y());
        ASSERT_GE(box, 0) << "a grasp off the boxes at " << g.center.transpose();
        ++per_box[static_cast<std::size_t>(box)];
    }
    for (const int n : per_box) EXPECT_GT(n, 0);
    EXPECT_GT(why.search.fixture, 0);  // the walls: graspable across, but fixtures
}

// Seen from the side, an object stands in front of the far wall: beside it in the image, with a
// step in depth between them. Here a box 2 cm high lies against a wall 9 cm high: its top is 5 cm
// below the rim, more than a depth edge, so it is a piece of its own, an object, and the wall is not.
// (In this frame's perspective the box's top reaches 1.5-3.8 cm in from the rim's outer edge on the
// floor plan: the box is asked about 30 px in from the wall, 2.7 cm, past container_wall_m.)
TEST(ObjectRegions, SplitAContainerAtDepthEdgesSoAnObjectBesideAWallIsNoWall) {
    BinOnTable bin;
    const int wall_inner_u = BinOnTable::kU0 + BinOnTable::kWallPx;
    bin.boxes.push_back(Box{wall_inner_u + 20.0, 200, 40, 40, 0.0, 0.02});
    bin.frame = Frame(bin.frame.rows, bin.frame.cols, [&](int u, int v) { return bin.depth(u, v); });
    const Config config;
    const DepthView depth = bin.frame.view();
    const RgbView no_rgb;
    const SupportPlane table = fit_support_plane(depth, config.foreground_min_height_m / 2.0);
    ObjectRegions objects;
    objects.reset(depth, no_rgb, config, table, bin.camera());
    const int box = objects.at(200, wall_inner_u + 30), wall = objects.at(200, wall_inner_u - 2);
    ASSERT_GT(box, 0);
    ASSERT_GT(wall, 0);
    EXPECT_NE(box, wall);
    EXPECT_FALSE(objects.fixture(box));
    EXPECT_TRUE(objects.fixture(wall));
}

// Axis-aligned boxes, ray-cast: the depth at (u, v) is the nearest box the pixel's ray meets (the
// slab method; the ray's component along the optical axis is 1, so its parameter is the depth),
// 0 where it meets none. The boxes lie in the camera frame (X right, Y down, Z ahead), or in a
// frame of their own where `pose` takes the camera frame to it.
struct CameraBox {
    Eigen::Vector3d lo, hi;
};

double cast(const std::vector<CameraBox>& boxes, const Camera& camera, int u, int v,
            const Eigen::Isometry3d& pose = Eigen::Isometry3d::Identity()) {
    const Eigen::Vector3d ray =
        pose.linear() * Eigen::Vector3d((u - camera.cx) / camera.fx, (v - camera.cy) / camera.fy, 1.0);
    const Eigen::Vector3d origin = pose.translation();
    double nearest = INFINITY;
    for (const CameraBox& b : boxes) {
        double t0 = 0.0, t1 = INFINITY;
        for (int k = 0; k < 3; ++k) {
            if (ray[k] == 0.0) {
                if (b.lo[k] > origin[k] || b.hi[k] < origin[k]) t0 = INFINITY;
                continue;
            }
            const double a = (b.lo[k] - origin[k]) / ray[k], c = (b.hi[k] - origin[k]) / ray[k];
            t0 = std::max(t0, std::min(a, c));
            t1 = std::min(t1, std::max(a, c));
        }
        if (t0 <= t1) nearest = std::min(nearest, t0);
    }
    return std::isfinite(nearest) ? nearest : 0.0;
}

// A bin whose walls rise square to its floor, seen from above, so that the camera sees the inner
// faces of its left and right walls at a slant. A box 3 cm high stands on the floor against the left
// wall: in the image its top runs into the wall's inner face with no depth step (0.55 m against
// 0.549 m where they meet). On the floor plan the box stands inside the wall's 1 cm: it is an
// object, the walls a fixture, and the box gets grasps.
struct BoxAgainstABinWall {
    static constexpr double kRimM = 0.51, kFloorM = 0.58, kWallM = 0.01;
    const Camera camera{500.0, 500.0, 319.5, 239.5};  // the table shows all round: the frame's support
    std::vector<CameraBox> boxes{
        {{-1.0, -1.0, kTableM}, {1.0, 1.0, kTableM + 0.1}},  // the table
        {{-0.18, -0.12, kFloorM}, {0.18, 0.12, kTableM}},    // the bin's floor
        {{-0.18, -0.12, kRimM}, {-0.18 + kWallM, 0.12, kFloorM}},
        {{0.18 - kWallM, -0.12, kRimM}, {0.18, 0.12, kFloorM}},
        {{-0.18, -0.12, kRimM}, {0.18, -0.12 + kWallM, kFloorM}},
        {{-0.18, 0.12 - kWallM, kRimM}, {0.18, 0.12, kFloorM}},
        {{-0.18 + kWallM, -0.03, 0.55}, {-0.12, 0.03, kFloorM}},  // the box, 5 x 6 cm, against the left wall
    };
    Frame frame{480, 640, [this](int u, int v) { return cast(boxes, camera, u, v); }};
    struct Pixel {
        int x, y;
    };
    // The pixel of a point in the camera frame.
    Pixel pixel(double x, double y, double z) const {
        return {static_cast<int>(std::lround(camera.cx + camera.fx * x / z)),
                static_cast<int>(std::lround(camera.cy + camera.fy * y / z))};
    }
};

TEST(ObjectRegions, SplitAContainerOnItsFloorPlanSoAnObjectLeaningOnAWallIsNoWall) {
    const BoxAgainstABinWall bin;
    const auto box_top = bin.pixel(-0.145, 0.0, 0.55), rim = bin.pixel(-0.175, 0.0, BoxAgainstABinWall::kRimM);
    const auto inner_face = bin.pixel(-0.17, 0.05, 0.545);  // above the floor, beside the box
    const auto where_they_meet = bin.pixel(-0.17, 0.0, 0.55);
    ASSERT_NEAR(bin.frame.depth[static_cast<std::size_t>(inner_face.y * bin.frame.cols + inner_face.x)], 0.545, 2e-3);
    // No depth step between the box's top and the wall's face beside it.
    const float meet =
        bin.frame.depth[static_cast<std::size_t>(where_they_meet.y * bin.frame.cols + where_they_meet.x)];
    const float wall_beside =
        bin.frame.depth[static_cast<std::size_t>(where_they_meet.y * bin.frame.cols + where_they_meet.x - 1)];
    ASSERT_LT(std::abs(meet - wall_beside), 0.005);
    const Config config;
    const DepthView depth = bin.frame.view();
    const RgbView no_rgb;
    const SupportPlane table = fit_support_plane(depth, config.foreground_min_height_m / 2.0);
    ASSERT_TRUE(table.found);
    ObjectRegions objects;
    objects.reset(depth, no_rgb, config, table, bin.camera);
    const int box = objects.at(box_top.y, box_top.x), wall = objects.at(rim.y, rim.x);
    ASSERT_GT(box, 0);
    ASSERT_GT(wall, 0);
    EXPECT_NE(box, wall);
    EXPECT_FALSE(objects.fixture(box));
    EXPECT_TRUE(objects.fixture(wall));
    EXPECT_EQ(objects.at(inner_face.y, inner_face.x), wall);

    Workspace workspace;
    const auto grasps = find_grasp(depth, no_rgb, bin.camera, config, 6, workspace);
    ASSERT_FALSE(grasps.empty());
    for (const Grasp& g : grasps) {
        ASSERT_TRUE(g.pose);
        const Eigen::Vector3d at = g.pose->block<3, 1>(0, 3);
        EXPECT_TRUE(at.x() > -0.17 && at.x() < -0.12 && std::abs(at.y()) < 0.03)
            << "a grasp off the box at " << at.transpose();
    }
}

namespace {

// A bin from the side, `tilt_deg` off vertical (world frame: z up, the table's top at 0), its
// floor's top `floor_top` over the table, its outside 2 x by 2 y: the camera sees the near wall's
// outer face and its rim. Every pixel of the near wall must be a fixture or off the objects, and
// every grasp must lie on the box in the middle.
void expect_the_near_wall_a_fixture_and_the_grasps_on_the_box(double tilt_deg, double floor_top, double x, double y) {
    SCOPED_TRACE(tilt_deg);
    constexpr double kWall = 0.01, kRim = 0.09;
    const std::vector<CameraBox> world{
        {{-1.0, -1.0, -0.1}, {1.0, 1.0, 0.0}},  // the table
        {{-x, -y, 0.0}, {x, y, floor_top}},
        {{-x, -y, 0.0}, {-x + kWall, y, kRim}},  // the near wall (the camera is at -x)
        {{x - kWall, -y, 0.0}, {x, y, kRim}},
        {{-x, -y, 0.0}, {x, -y + kWall, kRim}},
        {{-x, y - kWall, 0.0}, {x, y, kRim}},
        {{-0.03, -0.03, floor_top}, {0.03, 0.03, floor_top + 0.04}},  // a box, 6 cm, in the middle
    };
    // The camera 0.75 m from the bin's centre, tilt_deg off vertical towards -x, looking at it:
    // its z ahead, its x along world y, its y down the image.
    const double tilt = tilt_deg * M_PI / 180.0;
    const Eigen::Vector3d ahead(std::sin(tilt), 0.0, -std::cos(tilt)), right(0.0, -1.0, 0.0);
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear().col(0) = right;
    pose.linear().col(1) = ahead.cross(right);
    pose.linear().col(2) = ahead;
    pose.translation() = Eigen::Vector3d(0.0, 0.0, floor_top) - 0.75 * ahead;
    const Camera camera{500.0, 500.0, 319.5, 239.5};
    const Frame frame(480, 640, [&](int u, int v) { return cast(world, camera, u, v, pose); });
    const Config config;
    const DepthView depth = frame.view();
    const RgbView no_rgb;
    const SupportPlane table = fit_support_plane(depth, config.foreground_min_height_m / 2.0);
    ASSERT_TRUE(table.found);
    ObjectRegions objects;
    objects.reset(depth, no_rgb, config, table, camera);
    // The near wall's pixels: their rays meet it first.
    const CameraBox& near_wall = world[2];
    int near_wall_pixels = 0;
    for (int v = 0; v < frame.rows; ++v) {
        for (int u = 0; u < frame.cols; ++u) {
            const double z = frame.depth[static_cast<std::size_t>(v * frame.cols + u)];
            if (!(z > 0.0)) continue;
            const Eigen::Vector3d p =
                pose * Eigen::Vector3d((u - camera.cx) / camera.fx * z, (v - camera.cy) / camera.fy * z, z);
            if (((p - near_wall.lo).array() < -1e-6).any() || ((p - near_wall.hi).array() > 1e-6).any()) continue;
            ++near_wall_pixels;
            const int region = objects.at(v, u);
            EXPECT_TRUE(region == 0 || objects.fixture(region)) << u << ", " << v;
        }
    }
    EXPECT_GT(near_wall_pixels, 2000);  // its outer face and rim, seen
    Workspace workspace;
    const auto grasps = find_grasp(depth, no_rgb, camera, config, 6, workspace);
    ASSERT_FALSE(grasps.empty());
    for (const Grasp& g : grasps) {
        ASSERT_TRUE(g.pose);
        const Eigen::Vector3d at = pose * Eigen::Vector3d(g.pose->block<3, 1>(0, 3));
        EXPECT_TRUE(std::abs(at.x()) < 0.035 && std::abs(at.y()) < 0.035)
            << "a grasp off the box at " << at.transpose();
    }
}

}  // namespace

// From 35 degrees, the foot of the near wall's outer face, where it meets the table, is level with
// the bin's floor (not in front of it), so the wall's part in front of the floor touches the
// outside nowhere on that side; the outline there is the foot. Without it the face and the rim
// stood 10-12 cm from the outline on the floor plan and passed for an object (simulated bins at
// fixed35: 3-5 of 12 grasps across that rim).
TEST(ObjectRegions, SplitAContainerSeenFromTheSideKeepsItsNearWallAWall) {
    expect_the_near_wall_a_fixture_and_the_grasps_on_the_box(35.0, 0.02, 0.18, 0.12);
}

// From 60 degrees off vertical, a bin of the simulated bins' shape (24 x 32 cm inside, seen along
// the 24, its floor 1 cm thick): the near wall's outer face holds more of the region's samples than
// the floor, which shows only beyond the box. Only a plane parallel to the table may be the floor;
// when the fit took the best plane of any tilt, it found the wall, and the near wall's pixels passed
// for an object.
TEST(ObjectRegions, SplitAContainerSeenFromALowCameraByAFloorParallelToTheTable) {
    expect_the_near_wall_a_fixture_and_the_grasps_on_the_box(60.0, 0.01, 0.13, 0.17);
}

// A slab larger than an object, with a box on it: its top is parallel to the table and holds the
// box, but runs out to the region's border (a slab, or a sagging floor bulging in front of its
// plane, not a container). It is not split, by its floor or by the step around the box (a region
// larger than an object is not split at steps): the slab and the box stay one fixture.
TEST(ObjectRegions, DoNotSplitARegionWhoseFloorRunsToItsBorder) {
    const Box box{190, 140, 40, 40};
    const Frame frame(280, 380, [&](int u, int v) {
        if (!inside(u, v, 30, 30, 350, 250)) return kTableM;
        return Scene::inside(box, u, v) ? kTableM - 0.07 : kTableM - 0.03;
    });
    const Config config;
    const DepthView depth = frame.view();
    const RgbView no_rgb;
    const SupportPlane table = fit_support_plane(depth, config.foreground_min_height_m / 2.0);
    ObjectRegions objects;
    objects.reset(depth, no_rgb, config, table, Camera{500.0, 500.0, 189.5, 139.5});
    const int slab = objects.at(40, 40);
    ASSERT_GT(slab, 0);
    EXPECT_EQ(objects.at(140, 190), slab);
    EXPECT_FALSE(objects.fixture(slab));  // a fixture by its size alone, as the search judges it
}

// On a table the container rule changes nothing: the regions with a camera (which the rule needs)
// are the regions without one. A wall 0.42 m long is large enough for the rule to look at: its top
// is parallel to the table but runs out to its border, so it is no container.
TEST(ObjectRegions, OnATableAreTheSameWithAndWithoutTheContainerRule) {
    Scene s;
    s.rows = 240;
    s.cols = 420;
    s.boxes = {Box{210, 20, 380, 12}, Box{60, 100, 40, 40}, Box{200, 120, 50, 30, 0.3},
               Box{150, 190, 36, 36, 0.0, 0.08}};
    s.render();
    const Config config;
    const DepthView depth = s.depth_view();
    const RgbView no_rgb;
    const SupportPlane table = fit_support_plane(depth, config.foreground_min_height_m / 2.0);
    ObjectRegions with_camera, without;
    with_camera.reset(depth, no_rgb, config, table, test::camera_for(s));
    without.reset(depth, no_rgb, config, table);
    EXPECT_EQ(labels(with_camera, s.rows, s.cols), labels(without, s.rows, s.cols));
    EXPECT_FALSE(with_camera.fixture(with_camera.at(20, 210)));
}
