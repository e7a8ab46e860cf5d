#include "graspfind/clearance.hpp"

#include "graspfind/pipeline.hpp"
#include "scenes.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

using namespace graspfind;
using graspfind::test::Box;
using graspfind::test::Scene;

namespace {

// A camera 0.6 m above the table with fx = 500: a pixel is 1.2 mm on the table and 1.1 mm on
// the top of a 5 cm block.
constexpr double kTableM = 0.6;
constexpr double kFx = 500.0;
constexpr double kTopM = kTableM - 0.05;

double px(double metres, double depth_m = kTopM) {
    return metres * kFx / depth_m;
}

// A 5 cm block (4 cm along u) in the middle of a 200 x 260 view, and what else the test adds.
Scene block_and(std::vector<Box> others) {
    Scene s;
    s.rows = 200;
    s.cols = 260;
    s.table_depth_m = kTableM;
    s.boxes = {Box{130, 100, px(0.04), px(0.05), 0.0, 0.05}};
    for (const Box& b : others) s.boxes.push_back(b);
    s.render();
    return s;
}

// The candidate across the block along u: contacts on its two top edges.
Candidate across_block(const Scene& s) {
    const Box& b = s.boxes[0];
    Candidate c;
    c.p1 = {static_cast<int>(std::ceil(b.u - b.size_u / 2)), static_cast<int>(b.v)};
    c.p2 = {static_cast<int>(std::floor(b.u + b.size_u / 2)), static_cast<int>(b.v)};
    c.center = (c.p1 + c.p2).cast<double>() / 2.0;
    c.width_px = c.p2.x() - c.p1.x();
    c.angle = M_PI / 2;  // closing along u
    c.depth = kTopM;
    c.object_id = 1;
    return c;
}

// A box beside the block along +u, `gap_m` from its side, as tall as the block.
Box neighbour(const Scene& s, double gap_m, double width_m = 0.03, double height_m = 0.05) {
    const Box& b = s.boxes[0];
    const double inner = b.u + b.size_u / 2 + px(gap_m, kTableM - height_m);
    return Box{inner + px(width_m) / 2, b.v, px(width_m), px(0.06), 0.0, height_m};
}

Candidate checked(const Scene& s, const Config& config, bool with_camera = true) {
    Candidate c = across_block(s);
    const std::optional<Camera> camera =
        with_camera ? std::optional<Camera>{test::camera_for(s, kFx)} : std::optional<Camera>{};
    check_clearance(c, s.depth_view(), camera, config);
    return c;
}

// The message of the std::invalid_argument that validate(config) throws, or "" when it accepts it.
std::string rejection(const Config& config) {
    try {
        validate(config);
    } catch (const std::invalid_argument& e) {
        return e.what();
    }
    return "";
}

void expect_rejection_naming(const Config& config, const std::string& field) {
    EXPECT_NE(rejection(config).find(field), std::string::npos) << rejection(config);
}

}  // namespace

TEST(Clearance, OpenSpacePassesAndReportsThePreGraspOpeningAndClosingDepth) {
    const Scene s = block_and({});
    const Config config;
    const Candidate c = checked(s, config);
    EXPECT_TRUE(c.clearance_passed);
    EXPECT_DOUBLE_EQ(c.closing_depth_m, config.finger_depth_m);
    ASSERT_TRUE(c.pre_grasp_opening_m);
    // The contacts are the outermost top pixels, within a pixel of the 4 cm side.
    EXPECT_NEAR(*c.pre_grasp_opening_m, 0.04 + 2 * config.clearance_margin_m, 0.0015);
    EXPECT_NEAR(c.pre_grasp_opening_px, px(*c.pre_grasp_opening_m), 0.5);
}

TEST(Clearance, NeighbourTwoCentimetresBesideBlocksAWideGraspButNotANarrowOne) {
    Scene s = block_and({});
    s.boxes.push_back(neighbour(s, 0.02));
    s.render();
    Config narrow;  // 5 mm margin and 12 mm fingers: 3 mm to spare
    EXPECT_TRUE(checked(s, narrow).clearance_passed);
    Config wide;
    wide.clearance_margin_m = 0.05;  // opened fully, as the trials used to: the outer finger lands on the neighbour
    const Candidate c = checked(s, wide);
    EXPECT_FALSE(c.clearance_passed);
    EXPECT_DOUBLE_EQ(*c.pre_grasp_opening_m, wide.max_opening_m);
    EXPECT_DOUBLE_EQ(c.closing_depth_m, 0.0);  // the neighbour's top is level with the contacts
}

TEST(Clearance, ALowNeighbourStopsTheFingersAtItsTopWhereTheyStillClose) {
    Scene s = block_and({});
    s.boxes.push_back(neighbour(s, 0.01, 0.03, 0.04));  // its top 1 cm below the contacts, under the outer finger
    s.render();
    const Candidate c = checked(s, Config{});
    EXPECT_TRUE(c.clearance_passed);
    EXPECT_NEAR(c.closing_depth_m, 0.01, 1e-6);
}

TEST(Clearance, ANeighbourJustBelowTheContactsStopsTheFingersTooHighToHold) {
    Scene s = block_and({});
    s.boxes.push_back(neighbour(s, 0.01, 0.03, 0.047));  // its top 3 mm below the contacts
    s.render();
    const Config config;
    const Candidate c = checked(s, config);
    EXPECT_LT(c.closing_depth_m, config.min_closing_depth_m);
    EXPECT_NEAR(c.closing_depth_m, 0.003, 1e-6);
    EXPECT_FALSE(c.clearance_passed);
}

// The grasped block's own side, painted beyond its +u contact at `below_m` under its top, from
// u_from to u_to (pixels from the contact): a body that bulges out below the contact.
void paint_own_side(Scene& s, double below_m, double u_from_m, double u_to_m) {
    const Box& b = s.boxes[0];
    const int edge = static_cast<int>(std::floor(b.u + b.size_u / 2));
    for (int v = static_cast<int>(b.v - b.size_v / 2); v <= static_cast<int>(b.v + b.size_v / 2); ++v) {
        for (int u = edge + 1 + static_cast<int>(px(u_from_m)); u <= edge + static_cast<int>(px(u_to_m)); ++u) {
            s.at(u, v) = static_cast<float>(kTopM + below_m);
        }
    }
}

TEST(Clearance, TheGraspedBodyBulgingOutUnderAPadStopsItThereAndPassesWhenDeepEnough) {
    Scene s = block_and({});
    paint_own_side(s, 0.008, 0.0, 0.03);  // a flank 8 mm below the contact, reaching under the pad
    const Candidate deep = checked(s, Config{});
    EXPECT_TRUE(deep.clearance_passed);
    EXPECT_NEAR(deep.closing_depth_m, 0.008, 1e-6);
    paint_own_side(s, 0.002, 0.0, 0.03);  // 2 mm below: the pads would stop on it and close on nothing
    const Candidate shallow = checked(s, Config{});
    EXPECT_FALSE(shallow.clearance_passed);
    EXPECT_NEAR(shallow.closing_depth_m, 0.002, 1e-6);
}

TEST(Clearance, ARaggedOutlineWithTheContactInsideItOpensThePadsPastIt) {
    // A sensor's silhouette: two rows in four of the block's top stick out 2 px beyond its +u side,
    // and the contact lies 4 px (4.4 mm) inside that side, so the pad's inner face at the nominal
    // 5 mm margin is 0.6 mm past the side, over the protrusions, level with the contacts.
    Scene s = block_and({});
    const Box& b = s.boxes[0];
    const int edge = static_cast<int>(std::floor(b.u + b.size_u / 2));
    for (int v = static_cast<int>(b.v - b.size_v / 2); v <= static_cast<int>(b.v + b.size_v / 2); ++v) {
        if (v % 4 >= 2) continue;  // protrusions 2 px tall, 2 px apart
        for (int u = edge + 1; u <= edge + 2; ++u) s.at(u, v) = static_cast<float>(kTopM);
    }
    const Config config;
    Candidate c = across_block(s);
    c.p2.x() -= 4;
    c.center = (c.p1 + c.p2).cast<double>() / 2.0;
    c.width_px = c.p2.x() - c.p1.x();
    check_clearance(c, s.depth_view(), test::camera_for(s, kFx), config);
    EXPECT_TRUE(c.clearance_passed);
    EXPECT_DOUBLE_EQ(c.closing_depth_m, config.finger_depth_m);
    ASSERT_TRUE(c.pre_grasp_opening_m);
    Grasp posed;
    static_cast<Candidate&>(posed) = c;
    attach_pose(posed, s.depth_view(), test::camera_for(s, kFx));
    const double nominal = *posed.width_m + 2.0 * config.clearance_margin_m;
    EXPECT_GT(*c.pre_grasp_opening_m, nominal + 0.001);  // past the protrusions' 2.2 mm less 0.6
    EXPECT_LE(*c.pre_grasp_opening_m, nominal + 2.0 * config.clearance_margin_m);
    EXPECT_NEAR(c.pre_grasp_opening_px, px(*c.pre_grasp_opening_m), 0.5);
}

TEST(Clearance, FingersStoppedAlongTheSurfacesNormalComeFromAboveWhereThatIsFree) {
    // The block on a table tilted 30 degrees along v: the surface between the contacts faces 30
    // degrees off the optical axis, which is `down` here. Beside the +u finger stand two posts, 3
    // mm beyond its pad's ends along v and 2 cm above the contacts: the finger tilted with the
    // surface swings its footprint over one of them, the one from above passes between them.
    Scene s = block_and({});
    s.tilt_dv = std::tan(M_PI / 6.0) * kTableM / kFx;
    const Config config;
    const Box b = s.boxes[0];
    const double finger_u = b.u + b.size_u / 2 + px(config.clearance_margin_m + config.finger_thickness_m / 2);
    for (const double side : {-1.0, 1.0}) {
        const double post_v = b.v + side * px(config.finger_pad_width_m / 2 + 0.003 + 0.0025);
        s.boxes.push_back(Box{finger_u, post_v, px(config.finger_thickness_m), px(0.005), 0.0, 0.07});
    }
    s.render();
    const Camera camera = test::camera_for(s, kFx);
    Candidate tilted = across_block(s);
    check_clearance(tilted, s.depth_view(), camera, config);
    EXPECT_FALSE(tilted.clearance_passed);
    ASSERT_TRUE(tilted.approach);
    EXPECT_NEAR(tilted.approach->z(), std::cos(M_PI / 6.0), 0.01);  // the surface's normal

    Candidate from_above = across_block(s);
    check_clearance(from_above, s.depth_view(), camera, config, Eigen::Vector3d::UnitZ());
    EXPECT_TRUE(from_above.clearance_passed);
    EXPECT_DOUBLE_EQ(from_above.closing_depth_m, config.finger_depth_m);
    ASSERT_TRUE(from_above.approach);
    EXPECT_GT(from_above.approach->z(), 0.999);
    Grasp posed;
    static_cast<Candidate&>(posed) = from_above;
    attach_pose(posed, s.depth_view(), camera);  // the pose takes the approach the fingers fit along
    ASSERT_TRUE(posed.pose);
    const Eigen::Vector3d approach = posed.pose->block<3, 1>(0, 2);
    EXPECT_LT((approach - *from_above.approach).norm(), 1e-12);

    // Where the surface's own approach fits, it stays.
    Scene open = block_and({});
    open.tilt_dv = s.tilt_dv;
    open.render();
    Candidate free = across_block(open);
    check_clearance(free, open.depth_view(), camera, config, Eigen::Vector3d::UnitZ());
    EXPECT_TRUE(free.clearance_passed);
    ASSERT_TRUE(free.approach);
    EXPECT_NEAR(free.approach->z(), std::cos(M_PI / 6.0), 0.01);
}

TEST(Clearance, TheClosingStrokeBetweenAContactAndItsPadNeverBlocks) {
    Scene s = block_and({});
    const Config config;
    // The object's side 1 mm below the contact, out to 1 mm short of the pad's inner face.
    paint_own_side(s, 0.001, 0.0, config.clearance_margin_m - 0.001);
    const Candidate c = checked(s, config);
    EXPECT_TRUE(c.clearance_passed);
    EXPECT_DOUBLE_EQ(c.closing_depth_m, config.finger_depth_m);
}

TEST(Clearance, AFlankWhoseLastReadingIsWithinAPixelOfThePadOpensThePadsPastIt) {
    // The block's own side 1 mm below the contact, out to half a pixel short of the nominal pad's
    // inner face: the surface that reading saw may reach under the pad (a curved flank's widest
    // line lies between two readings), so the pads open a pixel's pitch further, no more.
    Scene s = block_and({});
    const Config config;
    paint_own_side(s, 0.001, 0.0, (px(config.clearance_margin_m) - 0.5) * kTopM / kFx);
    Candidate c = across_block(s);
    check_clearance(c, s.depth_view(), test::camera_for(s, kFx), config);
    EXPECT_TRUE(c.clearance_passed);
    ASSERT_TRUE(c.pre_grasp_opening_m);
    Grasp posed;
    static_cast<Candidate&>(posed) = c;
    attach_pose(posed, s.depth_view(), test::camera_for(s, kFx));
    const double nominal = *posed.width_m + 2.0 * config.clearance_margin_m;
    const double pitch_m = kTopM / kFx;                    // a pixel at the contacts' depth
    EXPECT_GT(*c.pre_grasp_opening_m, nominal + pitch_m);  // each pad moved out by at least a pitch
    EXPECT_LE(*c.pre_grasp_opening_m, nominal + 4.0 * pitch_m);
}

TEST(Clearance, APixelWideObstacleUnderAFingerBlocks) {
    // One reading 1 cm above the contacts under the +u finger, at an odd row and column, in the
    // part of the footprint that every opening up to the second margin covers: a handle's edge or
    // a neighbour's corner a pixel across is in the way, however the image is sampled.
    const Config config;
    for (const int offset : {0, 1}) {
        Scene s = block_and({});
        const Box& b = s.boxes[0];
        const int edge = static_cast<int>(std::floor(b.u + b.size_u / 2));
        int u = edge + static_cast<int>(std::lround(px(config.clearance_margin_m + 0.008)));
        int v = static_cast<int>(b.v);
        u += (u + offset) % 2;
        v += (v + offset) % 2;
        s.at(u, v) = static_cast<float>(kTopM - 0.01);
        const Candidate c = checked(s, config);
        EXPECT_FALSE(c.clearance_passed) << "at (" << u << ", " << v << ")";
        EXPECT_DOUBLE_EQ(c.closing_depth_m, 0.0);
    }
}

namespace {

// The block and a post as tall as it beside the outer (+u) finger's footprint along v, its near
// side `clear_m` beyond the pad's side (its first reading up to a pixel further).
Scene post_beside_the_pad(const Config& config, double clear_m) {
    Scene s = block_and({});
    const Box b = s.boxes[0];
    const double finger_u = b.u + b.size_u / 2 + px(config.clearance_margin_m + config.finger_thickness_m / 2);
    const double post_v = b.v + px(config.finger_pad_width_m / 2 + clear_m + 0.0025);
    s.boxes.push_back(Box{finger_u, post_v, px(config.finger_thickness_m), px(0.005), 0.0, 0.05});
    s.render();
    return s;
}

}  // namespace

TEST(Clearance, AReadingBesideTheFootprintDoesNotBlock) {
    const Config config;
    Scene s = post_beside_the_pad(config, 0.003);
    EXPECT_TRUE(checked(s, config).clearance_passed);
    s.boxes.back().v = s.boxes[0].v + px(config.finger_pad_width_m / 2);  // half of it in the footprint: it blocks
    s.render();
    EXPECT_FALSE(checked(s, config).clearance_passed);
}

TEST(Clearance, APostBesideThePadWithinTheLateralMarginBlocks) {
    // 2 mm clear of the pad's side (its first reading 2-3.1 mm): beyond a pixel's pitch (1.1 mm),
    // within a lateral margin of 4 mm.
    Config config;
    config.lateral_margin_m = 0.004;
    const Scene s = post_beside_the_pad(config, 0.002);
    EXPECT_FALSE(checked(s, config).clearance_passed);
    config.lateral_margin_m = 0.0;  // a pixel's pitch alone
    EXPECT_TRUE(checked(s, config).clearance_passed);
}

TEST(Clearance, ATallPostThatHidesAFingersPathFromTheCameraIsNotInItsWay) {
    // The block 90 px right of the optical axis, and a post 5 cm taller beside its -u finger, 2 mm
    // beyond the finger's outer face: the rays over the post's top lean outwards and go on to
    // cross the finger's path deeper down, but the post stands beside the path.
    Scene s = block_and({});
    Config config;
    config.palm_width_m = 0.0;  // the fingers alone: the palm, twice as wide, meets the post (ThePalm... below)
    s.boxes[0].u += 90;
    const Box b = s.boxes[0];
    const Camera camera = test::camera_for(s, kFx);
    const double contact_x = (std::ceil(b.u - b.size_u / 2) - camera.cx) * kTopM / kFx;  // p1, metres
    const double outer_face = contact_x - config.clearance_margin_m - config.finger_thickness_m;
    const double post_w = 0.006, post_h = 0.10, post_top = kTableM - post_h;
    const auto post = [&](double inner_edge_x) {
        return Box{camera.cx + (inner_edge_x - post_w / 2) * kFx / post_top,
                   b.v,
                   post_w * kFx / post_top,
                   px(0.03, post_top),
                   0.0,
                   post_h};
    };
    s.boxes.push_back(post(outer_face - 0.002));
    s.render();
    const Candidate beside = checked(s, config);
    EXPECT_TRUE(beside.clearance_passed);
    EXPECT_DOUBLE_EQ(beside.closing_depth_m, config.finger_depth_m);
    s.boxes.back() = post(outer_face + 0.004);  // 4 mm into the finger's footprint: now it is in the way
    s.render();
    const Candidate in_the_way = checked(s, config);
    EXPECT_FALSE(in_the_way.clearance_passed);
    EXPECT_DOUBLE_EQ(in_the_way.closing_depth_m, 0.0);
}

TEST(Clearance, APostInAFingersPathAboveThePadBlocksWhereverTheCameraSeesIt) {
    // The block 90 px right of the optical axis, and in its +u finger's footprint, by the finger's
    // outer face, a thin post whose top stands 4 cm above the contacts: in the finger's path on the
    // way down (its length, finger_length_m, reaches 4.5 cm above them), though not in the pad's
    // box. Seen from above and to the left, the post's top projects further out than that box
    // does, so a test reading only the pad's box (finger_length_m twice finger_depth_m, as before
    // session 13) misses it.
    Scene s = block_and({});
    Config config;
    config.palm_width_m = 0.0;  // the fingers alone
    s.cols = 360;               // room for the post's top, beyond the block
    s.boxes[0].u = (s.cols - 1) / 2.0 + 90;
    const Box b = s.boxes[0];
    const Camera camera = test::camera_for(s, kFx);
    const double contact_x = (std::floor(b.u + b.size_u / 2) - camera.cx) * kTopM / kFx;  // p2, metres
    const double outer_face = contact_x + config.clearance_margin_m + config.finger_thickness_m;
    const double post_w = 0.003, post_h = 0.09, post_top = kTableM - post_h;
    s.boxes.push_back(Box{camera.cx + (outer_face - 0.001 - post_w / 2) * kFx / post_top, b.v, post_w * kFx / post_top,
                          px(0.01, post_top), 0.0, post_h});
    s.render();
    const Candidate seen = checked(s, config);
    EXPECT_FALSE(seen.clearance_passed);
    EXPECT_DOUBLE_EQ(seen.closing_depth_m, 0.0);
    config.finger_length_m = 2.0 * config.finger_depth_m;  // the pad's box alone
    EXPECT_TRUE(checked(s, config).clearance_passed);
}

TEST(Clearance, ThePalmMeetsATallNeighbourBesideTheFingers) {
    // A neighbour 1 cm wide, 1 cm beyond the +u finger's outer face (4.7-5.7 cm out from the
    // grasp's origin): outside both fingers' footprints, inside the palm's (6.2 cm a side). The
    // palm's underside is finger_length_m (6 cm) above the tips, 4.5 cm above the contacts.
    Scene s = block_and({});
    Config config;
    const double beside = config.clearance_margin_m + config.finger_thickness_m + 0.01;
    const auto with_neighbour = [&](double gap_m, double height_m) {
        s.boxes.resize(1);
        s.boxes.push_back(neighbour(s, gap_m, 0.01, height_m));
        s.render();
        return checked(s, config);
    };
    // 6 cm taller than the block: the palm meets its top when the tips are level with the contacts.
    const Candidate tall = with_neighbour(beside, 0.11);
    EXPECT_FALSE(tall.clearance_passed);
    EXPECT_NEAR(tall.closing_depth_m, 0.0, 1e-3);
    // 5 cm taller: the tips get 1 cm below the contacts, deep enough to hold.
    const Candidate taller_by_5 = with_neighbour(beside, 0.10);
    EXPECT_TRUE(taller_by_5.clearance_passed);
    EXPECT_NEAR(taller_by_5.closing_depth_m, 0.01, 1e-3);
    // 4 cm taller: below the palm's underside when the tips are at full depth.
    EXPECT_DOUBLE_EQ(with_neighbour(beside, 0.09).closing_depth_m, config.finger_depth_m);
    // Beyond the palm's end (6.5 cm out), or with no palm, even the tallest is out of the way.
    EXPECT_DOUBLE_EQ(with_neighbour(0.045, 0.11).closing_depth_m, config.finger_depth_m);
    config.palm_width_m = 0.0;
    EXPECT_DOUBLE_EQ(with_neighbour(beside, 0.11).closing_depth_m, config.finger_depth_m);
}

TEST(Clearance, BinWallBlocksTheGraspTowardsItButNotTheOneAlongIt) {
    Scene s = block_and({});
    // A wall 1 cm beyond the block's +u side, 8 cm tall, running along v across the view.
    const Box b = s.boxes[0];
    const double wall_u = b.u + b.size_u / 2 + px(0.01, kTableM - 0.08) + px(0.005, kTableM - 0.08) / 2;
    s.boxes.push_back(Box{wall_u, 100, px(0.005, kTableM - 0.08), 198, 0.0, 0.08});
    s.render();
    EXPECT_FALSE(checked(s, Config{}).clearance_passed);

    Candidate along;  // across the block's 5 cm along v, parallel to the wall
    along.p1 = {static_cast<int>(b.u), static_cast<int>(std::ceil(b.v - b.size_v / 2))};
    along.p2 = {static_cast<int>(b.u), static_cast<int>(std::floor(b.v + b.size_v / 2))};
    along.center = (along.p1 + along.p2).cast<double>() / 2.0;
    along.width_px = along.p2.y() - along.p1.y();
    along.angle = 0.0;
    check_clearance(along, s.depth_view(), test::camera_for(s, kFx), Config{});
    EXPECT_TRUE(along.clearance_passed);
}

TEST(Clearance, TheObjectsOwnLipBlocks) {
    Scene s = block_and({});
    // The grasped top is a ledge: beyond its +u edge the same object rises 1 cm into a 2 cm lip.
    const Box b = s.boxes[0];
    const double lip_width = px(0.02, kTopM - 0.01);
    s.boxes.insert(s.boxes.begin(), Box{b.u + b.size_u / 2 + lip_width / 2 + 1, b.v, lip_width, b.size_v, 0.0, 0.06});
    std::swap(s.boxes[0], s.boxes[1]);  // the ledge stays boxes[0]
    s.render();
    EXPECT_FALSE(checked(s, Config{}).clearance_passed);
}

TEST(Clearance, WithoutACameraTheSameTestRunsInPixels) {
    Scene s = block_and({});
    s.boxes.push_back(neighbour(s, 0.02));
    s.render();
    Config narrow;
    const Candidate c = checked(s, narrow, false);
    EXPECT_TRUE(c.clearance_passed);
    EXPECT_FALSE(c.pre_grasp_opening_m);
    EXPECT_DOUBLE_EQ(c.pre_grasp_opening_px, c.width_px + 2 * narrow.clearance_margin_px);
    Config wide;
    wide.clearance_margin_px = 40.0;
    EXPECT_FALSE(checked(s, wide, false).clearance_passed);
}

// The block with a neighbour 2 cm away, and a config whose 5 cm margin puts a finger on it.
Scene block_beside_a_neighbour() {
    Scene s = block_and({});
    s.boxes.push_back(neighbour(s, 0.02));
    s.render();
    return s;
}

Config margin_of_5_cm() {
    Config wide;
    wide.clearance_margin_m = 0.05;
    return wide;
}

TEST(Clearance, DropBlockedErasesTheFailingCandidatesAndCountsThem) {
    const Scene s = block_beside_a_neighbour();
    const Camera camera = test::camera_for(s, kFx);
    const Config wide = margin_of_5_cm();
    Candidate free_side = across_block(s);
    free_side.p1 = {free_side.p1.x(), free_side.p1.y() - 10};  // a second candidate, shifted along v
    free_side.p2 = {free_side.p2.x(), free_side.p2.y() - 10};
    free_side.center.y() -= 10;
    std::vector<Candidate> candidates = {across_block(s), free_side};
    EXPECT_EQ(drop_blocked(candidates, s.depth_view(), camera, Config{}), 0);
    ASSERT_EQ(candidates.size(), 2u);
    EXPECT_TRUE(candidates[0].clearance_passed && candidates[1].clearance_passed);
    EXPECT_EQ(drop_blocked(candidates, s.depth_view(), camera, wide), 2);
    EXPECT_TRUE(candidates.empty());
}

// Required, the blocked candidates are dropped and counted; not required, every grasp returned
// still reports its clearance, and nothing is dropped.
TEST(Clearance, FindGraspDropsBlockedCandidatesOnlyWhenRequired) {
    const Scene s = block_beside_a_neighbour();
    const Camera camera = test::camera_for(s, kFx);
    Config wide = margin_of_5_cm();
    wide.require_clearance = false;
    Explanation reported, required;
    const auto grasps = find_grasp(s.depth_view(), s.rgb_view(), camera, wide, 50, thread_workspace(), &reported);
    EXPECT_EQ(reported.clearance_rejected, 0);
    const auto blocked =
        std::count_if(grasps.begin(), grasps.end(), [](const Grasp& g) { return !g.clearance_passed; });
    ASSERT_GT(blocked, 0);
    // Tested as chosen: every grasp returned that does not fit was set aside first, and more were
    // tested than fit.
    EXPECT_GE(reported.clearance_failed, blocked);
    EXPECT_GE(reported.clearance_tested,
              static_cast<int>(grasps.size()) - static_cast<int>(blocked) + reported.clearance_failed);
    EXPECT_NE(reported.summary().find(std::to_string(reported.clearance_failed) + " did not fit"), std::string::npos);
    wide.require_clearance = true;
    const auto kept = find_grasp(s.depth_view(), s.rgb_view(), camera, wide, 50, thread_workspace(), &required);
    EXPECT_GT(required.clearance_rejected, 0);
    EXPECT_EQ(required.clearance_tested, 0);  // dropped before scoring, not tested as chosen
    EXPECT_TRUE(std::all_of(kept.begin(), kept.end(), [](const Grasp& g) { return g.clearance_passed; }));
}

TEST(Clearance, FindGraspReportsTheClearanceOfEveryGrasp) {
    const Scene s = block_and({});
    const auto grasps = find_grasp(s.depth_view(), s.rgb_view(), test::camera_for(s, kFx), Config{}, 6);
    ASSERT_FALSE(grasps.empty());
    for (const Grasp& g : grasps) {
        EXPECT_TRUE(g.clearance_passed);
        EXPECT_DOUBLE_EQ(g.closing_depth_m, Config{}.finger_depth_m);
        ASSERT_TRUE(g.pre_grasp_opening_m && g.width_m);
        EXPECT_NEAR(*g.pre_grasp_opening_m, *g.width_m + 2 * Config{}.clearance_margin_m, 1e-12);
    }
}

TEST(ClearanceConfig, RejectsAPadWiderThanTheOpeningNamingTheField) {
    Config c;
    c.finger_pad_width_m = c.max_opening_m + 0.01;
    expect_rejection_naming(c, "finger_pad_width_m");
}

TEST(ClearanceConfig, RejectsANegativeClearanceNamingTheField) {
    Config c;
    c.clearance_margin_m = -0.001;
    expect_rejection_naming(c, "clearance_margin_m");
}

TEST(ClearanceConfig, RejectsAMinimumClosingDepthDeeperThanTheFingersGoNamingTheField) {
    Config c;
    c.min_closing_depth_m = c.finger_depth_m + 0.001;
    expect_rejection_naming(c, "min_closing_depth_m");
}

TEST(ClearanceConfig, RejectsAZeroMinimumClosingDepthNamingTheField) {
    Config c;
    c.min_closing_depth_m = 0.0;
    expect_rejection_naming(c, "min_closing_depth_m");
}

TEST(ClearanceConfig, RejectsAFingerShorterThanItsClosingDepthNamingTheField) {
    Config c;
    c.finger_length_m = c.finger_depth_m / 2.0;
    expect_rejection_naming(c, "finger_length_m");
    c.finger_length_m = 0.0;
    expect_rejection_naming(c, "finger_length_m");
}

TEST(ClearanceConfig, RejectsANegativePalmOrApproachNamingTheField) {
    Config c;
    c.palm_width_m = -0.01;
    expect_rejection_naming(c, "palm_width_m");
    c = Config{};
    c.palm_width_m = 0.0;  // no palm
    EXPECT_EQ(rejection(c), "");
    c.approach_distance_m = std::nan("");
    expect_rejection_naming(c, "approach_distance_m");
    c.approach_distance_m = -0.1;
    expect_rejection_naming(c, "approach_distance_m");
    c = Config{};
    c.lateral_margin_m = -0.001;
    expect_rejection_naming(c, "lateral_margin_m");
}

TEST(ClearanceConfig, RejectsAZeroDepthNamingTheField) {
    Config c;
    c.finger_depth_m = 0.0;
    expect_rejection_naming(c, "finger_depth_m");
}
