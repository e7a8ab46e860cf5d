// geometry.hpp on a plane seen by a pinhole camera: the answers are known in closed form.
#include "graspfind/geometry.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace graspfind {
namespace {

constexpr int kRows = 120, kCols = 160;
const Camera kCamera{500.0, 520.0, 79.5, 59.5};

//! The ray through pixel (u, v), scaled to z = 1.
Eigen::Vector3d ray(double u, double v) {
    return {(u - kCamera.cx) / kCamera.fx, (v - kCamera.cy) / kCamera.fy, 1.0};
}

// The depth image (float64) of the plane normal . X = offset: z = offset / (normal . ray).
struct PlaneImage {
    Eigen::Vector3d normal;
    double offset;
    std::vector<double> depth;

    PlaneImage(const Eigen::Vector3d& n, double d) : normal(n.normalized()), offset(d / n.norm()) {
        depth.resize(static_cast<std::size_t>(kRows * kCols));
        for (int v = 0; v < kRows; ++v) {
            for (int u = 0; u < kCols; ++u) depth[static_cast<std::size_t>(v * kCols + u)] = z_at(u, v);
        }
    }
    double z_at(double u, double v) const { return offset / normal.dot(ray(u, v)); }
    double& at(int u, int v) { return depth[static_cast<std::size_t>(v * kCols + u)]; }
    DepthView view() const { return view_of(depth, kRows, kCols); }
};

PlaneImage frontal() {
    return PlaneImage(Eigen::Vector3d(0.0, 0.0, 1.0), 0.8);  // z = 0.8 everywhere
}
PlaneImage tilted() {
    return PlaneImage(Eigen::Vector3d(0.3, -0.2, 1.0), 0.7);  // farther to the left and to the bottom
}

// A pixel's centre at u lies at (u + 0.5) s - 0.5 in an image resampled by s, and the two pixels
// see the same ray: halved, a RealSense's 424 x 240 stream from 848 x 480; doubled; 640 -> 424 x 240,
// which scales the axes apart.
TEST(Resized, TheSamePointOfTheImageSeesTheSameRay) {
    const Camera camera{615.0, 616.0, 318.2, 241.7, 640, 480};
    for (const auto& [width, height] : {std::pair{320, 240}, std::pair{1280, 960}, std::pair{424, 240}}) {
        const Camera c = resized(camera, width, height);
        EXPECT_EQ(c.width, width);
        EXPECT_EQ(c.height, height);
        const double sx = width / 640.0, sy = height / 480.0;
        for (const auto& [u, v] : {std::pair{0.0, 0.0}, std::pair{639.0, 479.0}, std::pair{100.0, 300.0}}) {
            const Eigen::Vector3d before = camera.backproject(u, v, 1.0);
            const Eigen::Vector3d after = c.backproject((u + 0.5) * sx - 0.5, (v + 0.5) * sy - 0.5, 1.0);
            EXPECT_NEAR((before - after).norm(), 0.0, 1e-12) << width << " x " << height << " at " << u << ", " << v;
        }
        // The image's outer corners map to its outer corners.
        EXPECT_NEAR(c.backproject(-0.5, -0.5, 1.0).x(), camera.backproject(-0.5, -0.5, 1.0).x(), 1e-12);
        EXPECT_NEAR(c.backproject(width - 0.5, 0.0, 1.0).x(), camera.backproject(639.5, 0.0, 1.0).x(), 1e-12);
    }
}

TEST(Resized, NamesAnUnknownSizeAndABadOne) {
    const auto message = [](const Camera& c, int w, int h) {
        try {
            resized(c, w, h);
        } catch (const std::invalid_argument& e) {
            return std::string(e.what());
        }
        return std::string("no error");
    };
    EXPECT_NE(message(kCamera, 80, 60).find("camera width and height"), std::string::npos);
    const Camera sized{500.0, 520.0, 79.5, 59.5, kCols, kRows};
    EXPECT_NE(message(sized, 0, 60).find("resized: width and height must be positive, got 0 x 60"), std::string::npos);
    EXPECT_NE(message(sized, 80, -1).find("got 80 x -1"), std::string::npos);
    EXPECT_NE(message(Camera{-1.0, 520.0, 79.5, 59.5, kCols, kRows}, 80, 60).find("fx"), std::string::npos);
}

TEST(PointAt, BackprojectsThePixelAtItsDepth) {
    const PlaneImage plane = frontal();
    const auto p = point_at(plane.view(), kCamera, 10, 99);
    ASSERT_TRUE(p);
    EXPECT_DOUBLE_EQ(p->x(), (10 - 79.5) * 0.8 / 500.0);
    EXPECT_DOUBLE_EQ(p->y(), (99 - 59.5) * 0.8 / 520.0);
    EXPECT_DOUBLE_EQ(p->z(), 0.8);
}

TEST(PointAt, NoneOutsideTheImage) {
    const PlaneImage plane = frontal();
    for (const auto& [u, v] : {std::pair{-1, 0}, std::pair{0, -1}, std::pair{kCols, 0}, std::pair{0, kRows}}) {
        EXPECT_FALSE(point_at(plane.view(), kCamera, u, v)) << u << ", " << v;
    }
    EXPECT_TRUE(point_at(plane.view(), kCamera, kCols - 1, kRows - 1));
}

TEST(PointAt, NoneOnAnInvalidDepth) {
    PlaneImage plane = frontal();
    const double invalid[] = {0.0, -0.5, std::numeric_limits<double>::quiet_NaN(),
                              std::numeric_limits<double>::infinity(), 1e31};
    for (const double z : invalid) {
        plane.at(40, 30) = z;
        EXPECT_FALSE(point_at(plane.view(), kCamera, 40, 30)) << z;
    }
}

TEST(SurfaceNormal, IsThePlanesNormalUpToSign) {
    const PlaneImage plane = tilted();
    for (const auto& [u, v] : {std::pair{20, 20}, std::pair{80, 60}, std::pair{150, 110}}) {
        for (const int reach : {1, 2, 5}) {
            const auto n = surface_normal(plane.view(), kCamera, u, v, reach);
            ASSERT_TRUE(n) << u << ", " << v;
            EXPECT_NEAR(n->norm(), 1.0, 1e-12);
            EXPECT_NEAR(std::abs(n->dot(plane.normal)), 1.0, 1e-9) << u << ", " << v << " reach " << reach;
        }
    }
}

TEST(SurfaceNormal, NoneWhereAPointItReadsIsMissing) {
    PlaneImage plane = tilted();
    EXPECT_FALSE(surface_normal(plane.view(), kCamera, 1, 60));          // u - 2 outside the image
    EXPECT_FALSE(surface_normal(plane.view(), kCamera, 80, kRows - 2));  // v + 2 outside
    EXPECT_TRUE(surface_normal(plane.view(), kCamera, 2, 2));            // just inside
    plane.at(80, 62) = std::numeric_limits<double>::quiet_NaN();         // the point below
    EXPECT_FALSE(surface_normal(plane.view(), kCamera, 80, 60));
    EXPECT_TRUE(surface_normal(plane.view(), kCamera, 80, 60, 1));  // reach 1 skips it
}

// The angle (radians) between a normal and the plane's, up to sign.
double tilt_from(const Eigen::Vector3d& n, const Eigen::Vector3d& truth) {
    return std::acos(std::min(1.0, std::abs(n.dot(truth))));
}

TEST(NormalBetween, IsThePlanesNormalOnAnExactPlane) {
    const PlaneImage plane = tilted();
    const auto n = normal_between(plane.view(), kCamera, {50.0, 40.0}, {90.0, 70.0});
    ASSERT_TRUE(n);
    EXPECT_NEAR(n->norm(), 1.0, 1e-12);
    EXPECT_LT(tilt_from(*n, plane.normal), 1e-6);
}

TEST(NormalBetween, StaysWithinThreeDegreesOnSensorNoiseWhereFourPointsTiltByTens) {
    // 2.6 mm of noise at 0.8 m (a structured-light sensor at twice its typical noise), 1.6 mm pixels.
    PlaneImage plane = frontal();
    std::mt19937 rng(7);
    std::normal_distribution<double> noise(0.0, 0.0026);
    for (double& z : plane.depth) z += noise(rng);
    double worst_fitted = 0.0, worst_four = 0.0;
    for (int k = 0; k < 10; ++k) {
        const Eigen::Vector2d p1(30.0 + 8 * k, 40.0 + 3 * k), p2 = p1 + Eigen::Vector2d(30.0, 20.0);
        const auto n = normal_between(plane.view(), kCamera, p1, p2);
        ASSERT_TRUE(n);
        worst_fitted = std::max(worst_fitted, tilt_from(*n, plane.normal));
        const Eigen::Vector2d mid = (p1 + p2) / 2.0;
        const auto four = surface_normal(plane.view(), kCamera, static_cast<int>(mid.x()), static_cast<int>(mid.y()));
        ASSERT_TRUE(four);
        worst_four = std::max(worst_four, tilt_from(*four, plane.normal));
    }
    EXPECT_LT(worst_fitted, 3.0 * M_PI / 180.0);  // some 1.5 mm over a finger's 3 cm
    EXPECT_GT(worst_four, 20.0 * M_PI / 180.0);   // what the pose read before
}

TEST(NormalBetween, IgnoresTheTableBesideANarrowTopAndAFlyingPixel) {
    // A frontal top 5 cm above a tilted table, 10 px wide across a 40 px grasp: the square between
    // the contacts is mostly table, 5 cm and more deeper, which the slope gate leaves out.
    PlaneImage scene = tilted();
    for (int v = 0; v < kRows; ++v) {
        for (int u = 0; u < kCols; ++u) {
            if (v >= 55 && v < 65 && u >= 50 && u <= 110) scene.at(u, v) = 0.60;
        }
    }
    scene.at(80, 60) = 0.63;  // a mixed reading between the top and the table
    const auto n = normal_between(scene.view(), kCamera, {60.0, 60.0}, {100.0, 60.0});
    ASSERT_TRUE(n);
    EXPECT_LT(tilt_from(*n, Eigen::Vector3d::UnitZ()), 1e-6);
}

TEST(NormalBetween, NoneBetweenContactsTooCloseOrWithoutReadings) {
    PlaneImage plane = frontal();
    EXPECT_FALSE(normal_between(plane.view(), kCamera, {50.0, 50.0}, {50.0, 50.0}));  // one point
    EXPECT_FALSE(normal_between(plane.view(), kCamera, {50.0, 50.0}, {55.0, 50.0}));  // the insets meet
    for (double& z : plane.depth) z = 0.0;
    EXPECT_FALSE(normal_between(plane.view(), kCamera, {30.0, 50.0}, {90.0, 50.0}));  // no readings
}

TEST(RayPlane, MeetsThePlaneWhereThePixelSeesIt) {
    const PlaneImage plane = tilted();
    const Eigen::Vector3d on_plane = plane.offset * plane.normal;
    for (const auto& [u, v] : {std::pair{0.0, 0.0}, std::pair{79.5, 59.5}, std::pair{133.25, 17.75}}) {
        const auto x = ray_plane(kCamera, {u, v}, plane.normal, on_plane);
        ASSERT_TRUE(x);
        EXPECT_NEAR(plane.normal.dot(*x), plane.offset, 1e-12);
        EXPECT_NEAR(x->z(), plane.z_at(u, v), 1e-12);
        const Eigen::Vector2d seen = project(kCamera, *x);
        EXPECT_NEAR(seen.x(), u, 1e-9);
        EXPECT_NEAR(seen.y(), v, 1e-9);
    }
}

TEST(RayPlane, NoneForARayParallelToThePlane) {
    // The plane x = 0.1: the ray through the principal point runs along it, never meeting it.
    const Eigen::Vector3d normal(1.0, 0.0, 0.0), point(0.1, 0.0, 1.0);
    EXPECT_FALSE(ray_plane(kCamera, {kCamera.cx, kCamera.cy}, normal, point));
    EXPECT_TRUE(ray_plane(kCamera, {kCamera.cx + 10.0, kCamera.cy}, normal, point));
}

TEST(RayPlane, NoneForAPlaneBehindTheCamera) {
    const Eigen::Vector3d normal(0.0, 0.0, 1.0);
    EXPECT_FALSE(ray_plane(kCamera, {10.0, 20.0}, normal, Eigen::Vector3d(0.0, 0.0, -1.0)));
    EXPECT_TRUE(ray_plane(kCamera, {10.0, 20.0}, normal, Eigen::Vector3d(0.0, 0.0, 1.0)));
}

TEST(Project, InvertsBackproject) {
    for (const auto& [u, v, z] :
         {std::tuple{0.0, 0.0, 0.5}, std::tuple{159.0, 119.0, 2.0}, std::tuple{-30.0, 200.5, 0.1}}) {
        const Eigen::Vector2d p = project(kCamera, kCamera.backproject(u, v, z));
        EXPECT_NEAR(p.x(), u, 1e-12);
        EXPECT_NEAR(p.y(), v, 1e-12);
    }
    // The principal point is where the optical axis lands.
    const Eigen::Vector2d centre = project(kCamera, Eigen::Vector3d(0.0, 0.0, 3.0));
    EXPECT_EQ(centre, Eigen::Vector2d(kCamera.cx, kCamera.cy));
}

TEST(PerpendicularInPlane, OnAFrontalPlaneIsTheImagePerpendicular) {
    const PlaneImage plane = frontal();
    const Eigen::Vector3d on_plane(0.0, 0.0, 0.8);
    const Eigen::Vector2d p1(60.0, 40.0), tangent(1.0, 0.0);
    for (const double sign : {1.0, -1.0}) {
        const auto d = perpendicular_in_plane(kCamera, p1, tangent, {0.3, sign}, plane.normal, on_plane);
        ASSERT_TRUE(d);
        EXPECT_NEAR(d->x(), 0.0, 1e-9);
        EXPECT_NEAR(d->y(), sign, 1e-9);  // oriented along `inward`
    }
}

TEST(PerpendicularInPlane, OnATiltedPlaneRunsPerpendicularToTheEdgeIn3D) {
    const PlaneImage plane = tilted();
    const Eigen::Vector3d on_plane = plane.offset * plane.normal;
    const Eigen::Vector2d p1(100.0, 30.0), tangent = Eigen::Vector2d(1.0, 0.4).normalized();
    const Eigen::Vector2d inward(-tangent.y(), tangent.x());
    const auto d = perpendicular_in_plane(kCamera, p1, tangent, inward, plane.normal, on_plane);
    ASSERT_TRUE(d);
    EXPECT_NEAR(d->norm(), 1.0, 1e-12);
    EXPECT_GE(d->dot(inward), 0.0);
    const Eigen::Vector3d at_p1 = *ray_plane(kCamera, p1, plane.normal, on_plane);
    const Eigen::Vector3d edge = *ray_plane(kCamera, p1 + tangent, plane.normal, on_plane) - at_p1;
    const Eigen::Vector3d across = *ray_plane(kCamera, p1 + 5.0 * *d, plane.normal, on_plane) - at_p1;
    EXPECT_NEAR(edge.normalized().dot(across.normalized()), 0.0, 1e-9);
    // Not the image perpendicular: perspective turns it.
    EXPECT_GT(std::abs(d->dot(tangent)), 1e-3);
    // The overload given ray_plane's points answers the same.
    const auto same = perpendicular_in_plane(kCamera, p1, at_p1, at_p1 + edge, inward, plane.normal);
    ASSERT_TRUE(same);
    EXPECT_NEAR((*same - *d).norm(), 0.0, 1e-12);
}

TEST(PerpendicularInPlane, NoneWhenThePlaneIsSeenEdgeOn) {
    // The plane x = 0 holds the camera centre: the rays through u = cx run inside it.
    const Eigen::Vector3d normal(1.0, 0.0, 0.0), point(0.0, 0.0, 1.0);
    EXPECT_FALSE(perpendicular_in_plane(kCamera, {kCamera.cx, 30.0}, {0.0, 1.0}, {1.0, 0.0}, normal, point));
    EXPECT_FALSE(perpendicular_in_plane(kCamera, {kCamera.cx, 30.0}, std::nullopt, Eigen::Vector3d(0.0, 0.0, 1.0),
                                        {1.0, 0.0}, normal));
}

}  // namespace
}  // namespace graspfind
