// The edge normal (normals.hpp) on boxes and on a crease, with known answers.
#include "normals.hpp"

#include "scenes.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <utility>
#include <vector>

namespace graspfind {
namespace {

using test::Box;
using test::Scene;

constexpr double kTolerance = 0.3;  // antipodal_tolerance, rad
constexpr double kFriction = 0.5;   // friction_coef: the cone's half-angle is atan(0.5), 0.4636 rad

// One box, 40 x 40 pixels centred at (80, 60): its top face spans u and v in [60, 100] and [40, 80].
Scene one_box() {
    Scene s;
    s.boxes.push_back(Box{80.0, 60.0});
    s.render();
    return s;
}

// The normals of a frame, with what they read kept alive beside them.
struct Normals {
    DepthView depth;
    GradientTiles tiles;
    std::optional<Camera> camera;
    std::optional<EdgeNormals> normals;

    explicit Normals(const DepthView& d, std::optional<Camera> c = std::nullopt) : depth(d), camera(c) {
        tiles.reset(depth);
        Config config;
        config.antipodal_tolerance = kTolerance;
        config.friction_coef = kFriction;
        normals.emplace(depth, tiles, camera, config);
    }
    const EdgeNormals& operator*() const { return *normals; }
    const EdgeNormals* operator->() const { return &*normals; }
};

TEST(NormalAt, PointsOutwardAcrossEachSideOfABox) {
    const Scene s = one_box();
    const Normals n(s.depth_view());
    // The near-side pixel of each side, and the outward normal there (v down).
    const struct {
        int r, c;
        double u, v;
    } sides[] = {{60, 60, -1.0, 0.0}, {60, 100, 1.0, 0.0}, {40, 80, 0.0, -1.0}, {80, 80, 0.0, 1.0}};
    for (const auto& side : sides) {
        // Expecting the gradient's own direction: (gx, gy) with gy up, so (u, -v).
        const auto normal = n->normal_at(side.r, side.c, side.u, -side.v);
        ASSERT_TRUE(normal) << side.r << ", " << side.c;
        EXPECT_NEAR(normal->u, side.u, 1e-12) << side.r << ", " << side.c;
        EXPECT_NEAR(normal->v, side.v, 1e-12) << side.r << ", " << side.c;
    }
}

TEST(NormalAt, NoneWhereNoGradientAgrees) {
    const Scene s = one_box();
    const Normals n(s.depth_view());
    EXPECT_FALSE(n->normal_at(60, 80, 1.0, 0.0));  // the middle of the top face: no gradient
    EXPECT_FALSE(n->normal_at(60, 60, 1.0, 0.0));  // the left side, expecting the wrong way
    EXPECT_TRUE(n->normal_at(60, 60, -1.0, 0.0));
}

TEST(AgreeingSum, SumsOnlyTheAgreeingGradientsAndClipsAtTheBorder) {
    Scene s = one_box();
    const Normals n(s.depth_view());
    // At the left side's near pixel the window holds the side's two columns of gradient
    // (u = 59 and 60, five rows each), each gx = (0.55 - 0.6) / 2.
    const GradientSum sum = n->agreeing_sum(60, 60, -1.0, 0.0);
    const double gx = (0.55f - 0.6f) / 2.0;
    EXPECT_NEAR(sum.x, 10 * gx, 1e-6);
    EXPECT_EQ(sum.y, 0.0);
    const GradientSum none = n->agreeing_sum(60, 60, 1.0, 0.0);
    EXPECT_EQ(none.x, 0.0);
    EXPECT_EQ(none.y, 0.0);
    const GradientSum corner = n->agreeing_sum(0, 0, 1.0, 0.0);  // a 3 x 3 window: nothing there
    EXPECT_EQ(corner.x, 0.0);
}

TEST(AgreesAtStep, DecidesAsNormalAtAndTheFrictionConeDo) {
    Scene s;
    s.boxes.push_back(Box{80.0, 60.0, 50.0, 30.0, 0.4});  // rotated: normals at every angle near its corners
    s.render();
    const Normals n(s.depth_view());
    int agreed = 0, checked = 0;
    for (int r = 2; r + 2 < s.rows; r += 3) {
        for (int c = 2; c + 2 < s.cols; c += 3) {
            for (double angle = 0.0; angle < 2 * M_PI; angle += 0.37) {
                const ImageNormal expected{std::cos(angle), std::sin(angle)};
                const auto normal = n->normal_at(r, c, expected.u, -expected.v);
                const bool reference =
                    normal && !n->outside_friction_cone(normal->u * expected.u + normal->v * expected.v);
                ASSERT_EQ(n->agrees_at_step(r, c, expected), reference) << r << ", " << c << " at " << angle;
                agreed += reference ? 1 : 0;
                ++checked;
            }
        }
    }
    EXPECT_GT(agreed, 20);  // the test saw both answers
    EXPECT_LT(agreed, checked);
}

TEST(BeyondAntipodalTolerance, ComparesTheAngleWithTheTolerance) {
    const Scene s = one_box();
    const Normals n(s.depth_view());
    EXPECT_FALSE(n->beyond_antipodal_tolerance(1.0));
    EXPECT_FALSE(n->beyond_antipodal_tolerance(std::cos(kTolerance - 1e-3)));
    EXPECT_TRUE(n->beyond_antipodal_tolerance(std::cos(kTolerance + 1e-3)));
    // Within 1e-9 of cos(tolerance) the angle itself decides.
    EXPECT_FALSE(n->beyond_antipodal_tolerance(std::cos(kTolerance - 2e-9)));
    EXPECT_TRUE(n->beyond_antipodal_tolerance(std::cos(kTolerance + 2e-9)));
    EXPECT_TRUE(n->beyond_antipodal_tolerance(-1.0));
    EXPECT_FALSE(n->beyond_antipodal_tolerance(1.0 + 1e-12));  // rounding past 1 is clamped
}

TEST(OutsideFrictionCone, ComparesTheAngleWithTheConesHalfAngle) {
    const Scene s = one_box();
    const Normals n(s.depth_view());
    const double cone = std::atan(kFriction);
    EXPECT_FALSE(n->outside_friction_cone(std::cos(cone - 1e-3)));
    EXPECT_TRUE(n->outside_friction_cone(std::cos(cone + 1e-3)));
    // Between the antipodal tolerance (0.3) and the cone (0.46): inside the one, beyond the other.
    EXPECT_FALSE(n->outside_friction_cone(std::cos(0.4)));
    EXPECT_TRUE(n->beyond_antipodal_tolerance(std::cos(0.4)));
}

// A top face at z = 0.5 for u <= 80 turning, at the crease u = 80, into a face that falls away
// to the right: the camera sees no depth step there.
struct Crease {
    static constexpr int kRows = 60, kCols = 120;
    Camera camera{300.0, 300.0, 59.5, 29.5};
    std::vector<float> depth;
    Crease() : depth(static_cast<std::size_t>(kRows * kCols)) {
        for (int v = 0; v < kRows; ++v) {
            for (int u = 0; u < kCols; ++u) {
                depth[static_cast<std::size_t>(v * kCols + u)] =
                    static_cast<float>(u <= 80 ? 0.5 : 0.5 + 0.01 * (u - 80));
            }
        }
    }
    DepthView view() const { return view_of(depth, kRows, kCols); }
};

TEST(CreaseNormal, PointsWhereTheSurfaceFallsAway) {
    Crease crease;
    const DepthView view = crease.view();
    const Normals n(view, crease.camera);
    const Eigen::Vector3d top_normal(0.0, 0.0, 1.0), top_point(0.0, 0.0, 0.5);
    for (const int c : {82, 90, 110}) {
        const auto normal = n->crease_normal(top_normal, top_point, 30, c);
        ASSERT_TRUE(normal) << c;
        EXPECT_NEAR(normal->u, 1.0, 1e-9) << c;
        EXPECT_NEAR(normal->v, 0.0, 1e-9) << c;
    }
    // On the top face itself the faces do not differ: no crease there.
    EXPECT_FALSE(n->crease_normal(top_normal, top_point, 30, 40));
}

TEST(CreaseNormal, NoneWhereANeighbourHasNoReading) {
    Crease crease;
    crease.depth[static_cast<std::size_t>(31 * Crease::kCols + 90)] = 0.0f;  // below (30, 90)
    const DepthView view = crease.view();
    const Normals n(view, crease.camera);
    const Eigen::Vector3d top_normal(0.0, 0.0, 1.0), top_point(0.0, 0.0, 0.5);
    EXPECT_FALSE(n->crease_normal(top_normal, top_point, 30, 90));
    EXPECT_TRUE(n->crease_normal(top_normal, top_point, 30, 92));
}

TEST(OnStablePatch, HoldsMidSideAndFailsAtACorner) {
    const Scene s = one_box();
    const Normals n(s.depth_view());
    const ImageNormal left{-1.0, 0.0};
    const auto agrees = [&](int y, int x) { return n->agrees_at_step(y, x, left); };
    EXPECT_TRUE(n->on_stable_patch(60, 60, left, 10.0, agrees));   // rows 50 to 70 of the left side
    EXPECT_FALSE(n->on_stable_patch(42, 60, left, 10.0, agrees));  // row 32 is past the corner
    // Every sample must be an interior pixel.
    const auto always = [](int, int) { return true; };
    EXPECT_TRUE(n->on_stable_patch(60, 60, left, 58.0, always));
    EXPECT_FALSE(n->on_stable_patch(60, 60, left, 60.0, always));
}

// The patch's ends and its half-way points are all asked, so a notch half-way along fails it.
TEST(OnStablePatch, AsksHalfWayAsWellAsTheEnds) {
    const Scene s = one_box();
    const Normals n(s.depth_view());
    const ImageNormal left{-1.0, 0.0};
    std::vector<int> rows_asked;
    const auto record = [&](int y, int) {
        rows_asked.push_back(y);
        return true;
    };
    EXPECT_TRUE(n->on_stable_patch(60, 60, left, 10.0, record));
    std::sort(rows_asked.begin(), rows_asked.end());
    EXPECT_EQ(rows_asked, (std::vector<int>{50, 55, 65, 70}));
    const auto notch_at_65 = [](int y, int) { return y != 65; };
    EXPECT_FALSE(n->on_stable_patch(60, 60, left, 10.0, notch_at_65));
}

// An upright cylinder seen from above: its rim turns by half_length / radius over half a patch.
// Inside the friction cone (atan 0.5 = 0.46 rad) for a 30-pixel radius and a 5-pixel half
// patch (0.17 rad); outside it for a 9-pixel radius (0.56 rad).
TEST(OnStablePatch, HoldsOnACylindersRimUnlessItCurvesPastTheCone) {
    for (const auto& [radius, stable] : {std::pair{30.0, true}, std::pair{9.0, false}}) {
        Scene s;
        s.boxes.push_back(Box{80.0, 60.0, 2 * radius, 2 * radius});
        s.boxes.back().round = true;
        s.render();
        const Normals n(s.depth_view());
        // The rim's leftmost near-side pixel, and its outward normal.
        const int r = 60, c = static_cast<int>(std::ceil(80.0 - radius));
        const ImageNormal left{-1.0, 0.0};
        const auto agrees = [&](int y, int x) { return n->agrees_at_step(y, x, left); };
        EXPECT_EQ(n->on_stable_patch(r, c, left, 5.0, agrees), stable) << radius;
    }
}

}  // namespace
}  // namespace graspfind
