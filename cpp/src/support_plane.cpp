#include "graspfind/support_plane.hpp"

#include "graspfind/depth.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

namespace graspfind {
namespace {

// The plane through three samples, or none when they are collinear in (u, v).
std::optional<Eigen::Vector3d> plane_through(const PlaneSample& s0, const PlaneSample& s1, const PlaneSample& s2) {
    Eigen::Matrix3d a;
    a << s0.u, s0.v, 1.0, s1.u, s1.v, 1.0, s2.u, s2.v, 1.0;
    if (std::abs(a.determinant()) < 1e-9) return std::nullopt;
    return Eigen::Vector3d(a.partialPivLu().solve(Eigen::Vector3d(s0.w, s1.w, s2.w)));
}

// Where sample s lies against plane p: on it (within tolerance_m of depth), behind it (farther),
// or in front. Where the ray meets the plane behind the camera, everything is in front.
enum class Side { on, behind, in_front };

Side side_of(const Eigen::Vector3d& p, const PlaneSample& s, double tolerance_m) {
    const double w = p[0] * s.u + p[1] * s.v + p[2];
    if (!(w > 0.0)) return Side::in_front;
    const double excess = s.z - 1.0 / w;
    if (std::abs(excess) <= tolerance_m) return Side::on;
    return excess > 0.0 ? Side::behind : Side::in_front;
}

// A plane's samples on it and behind it. The support rule: a plane may be the support when at
// most half as many samples lie behind it as on it; of those, the one with most on it is.
struct Tally {
    long long on = 0, behind = 0;
    bool may_support() const { return 2 * behind <= on; }
};

// The tally of plane p, counted until it can no longer be a support with more than `best_on`
// samples on it (a count stopped early is never used: only such a plane is kept).
Tally tally(const Eigen::Vector3d& p, const std::vector<PlaneSample>& samples, double tolerance_m, long long best_on) {
    Tally t;
    const auto n = static_cast<long long>(samples.size());
    for (long long k = 0; k < n; ++k) {
        const long long most_on = t.on + (n - k);
        if (most_on <= best_on || 2 * t.behind > most_on) break;
        const Side s = side_of(p, samples[static_cast<std::size_t>(k)], tolerance_m);
        t.on += s == Side::on ? 1 : 0;
        t.behind += s == Side::behind ? 1 : 0;
    }
    return t;
}

// The rows of the least-squares problem on p's inliers: 1/z = a u + b v + c.
template <class RowFn>
void for_each_inlier(const Eigen::Vector3d& p, const std::vector<PlaneSample>& samples, double tolerance_m,
                     RowFn&& fn) {
    for (const PlaneSample& s : samples) {
        if (side_of(p, s, tolerance_m) == Side::on) fn(s);
    }
}

// Least squares on p's inliers by QR (the result's plane), or p where they are too few.
Eigen::Vector3d refitted(const Eigen::Vector3d& p, const std::vector<PlaneSample>& samples, long long inliers,
                         double tolerance_m) {
    if (inliers < 3) return p;
    Eigen::MatrixX3d a(static_cast<Eigen::Index>(inliers), 3);
    Eigen::VectorXd w(static_cast<Eigen::Index>(inliers));
    Eigen::Index row = 0;
    for_each_inlier(p, samples, tolerance_m, [&](const PlaneSample& s) {
        if (row == a.rows()) return;
        a.row(row) << s.u, s.v, 1.0;
        w[row++] = s.w;
    });
    return a.topRows(row).colPivHouseholderQr().solve(w.head(row));
}

// The same by the normal equations, a 3 x 3 solve: what a draw's refit needs (LO-RANSAC), ten
// times cheaper, and close enough to find the inliers again.
Eigen::Vector3d refitted_quickly(const Eigen::Vector3d& p, const std::vector<PlaneSample>& samples,
                                 double tolerance_m) {
    Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
    Eigen::Vector3d atw = Eigen::Vector3d::Zero();
    for_each_inlier(p, samples, tolerance_m, [&](const PlaneSample& s) {
        const Eigen::Vector3d x(s.u, s.v, 1.0);
        ata.noalias() += x * x.transpose();
        atw += x * s.w;
    });
    const Eigen::LDLT<Eigen::Matrix3d> solve(ata);
    if (solve.info() != Eigen::Success || !(std::abs(ata.determinant()) > 0.0)) return p;
    return solve.solve(atw);
}

SupportPlane as_plane(const Eigen::Vector3d& p) {
    return SupportPlane{p[0], p[1], p[2], true};
}

// The samples by grid cell, for drawing neighbours: -1 where a cell has none.
struct SampleGrid {
    int rows = 0, cols = 0;
    std::vector<int> index;
    std::vector<std::pair<int, int>> cell_of;  // each sample's (row, column) on the grid

    SampleGrid(const std::vector<PlaneSample>& samples, int step) {
        // Samples lie on integral pixels step / 2 + i step: the cell is exact in integers.
        const auto cell = [&](double x) { return (static_cast<int>(x) - step / 2) / step; };
        cell_of.reserve(samples.size());
        for (const PlaneSample& s : samples) {
            cell_of.emplace_back(cell(s.v), cell(s.u));
            rows = std::max(rows, cell_of.back().first + 1);
            cols = std::max(cols, cell_of.back().second + 1);
        }
        index.assign(static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols), -1);
        for (std::size_t i = 0; i < samples.size(); ++i) {
            index[static_cast<std::size_t>(cell_of[i].first * cols + cell_of[i].second)] = static_cast<int>(i);
        }
    }
};

// How far (in grid cells, each way) a local draw's second and third samples lie from its first:
// a 7 x 7 window, about a tenth of a 640 x 480 image across.
constexpr int kLocalDrawCells = 3;

}  // namespace

std::optional<SupportPlane::InCamera> SupportPlane::in_camera(const Camera& camera) const {
    const Eigen::Vector3d n(a * camera.fx, b * camera.fy, a * camera.cx + b * camera.cy + c);
    if (!found || !(n.norm() > 0.0)) return std::nullopt;
    return InCamera{n.normalized(), 1.0 / n.norm()};
}

std::optional<Eigen::Vector3d> SupportPlane::normal(const Camera& camera) const {
    const auto plane = in_camera(camera);
    return plane ? std::optional<Eigen::Vector3d>(plane->normal) : std::nullopt;
}

int support_grid_step(int rows, int cols) {
    return std::max(1, static_cast<int>(std::sqrt(static_cast<double>(rows) * cols / 1500.0)));
}

SupportPlane fit_support_plane(const std::vector<PlaneSample>& samples, int step, double tolerance_m,
                               const std::function<bool(const SupportPlane&)>& admits) {
    SupportPlane plane;
    if (samples.size() < 3) return plane;
    const auto admitted = [&](const Eigen::Vector3d& p) { return !admits || admits(as_plane(p)); };

    const SampleGrid grid(samples, step);
    std::mt19937 rng(20261214u);    // fixed: the same frame always gives the same plane
    std::mt19937 local(20261218u);  // the local draws' own stream: the global ones are as they were
    const auto pick = [&] { return samples[rng() % samples.size()]; };
    // A sample within kLocalDrawCells of sample `first` on the grid, other than it; `first` itself
    // where the window shows no other after a few tries (the draw is then degenerate, skipped).
    const auto near = [&](std::size_t first) {
        const auto [r0, c0] = grid.cell_of[first];
        constexpr int side = 2 * kLocalDrawCells + 1;
        for (int attempt = 0; attempt < 8; ++attempt) {
            const int r = r0 + static_cast<int>(local() % side) - kLocalDrawCells;
            const int c = c0 + static_cast<int>(local() % side) - kLocalDrawCells;
            if (r < 0 || c < 0 || r >= grid.rows || c >= grid.cols) continue;
            const int i = grid.index[static_cast<std::size_t>(r * grid.cols + c)];
            if (i >= 0 && static_cast<std::size_t>(i) != first) return samples[static_cast<std::size_t>(i)];
        }
        return samples[first];
    };
    const auto n = static_cast<long long>(samples.size());
    Eigen::Vector3d best = Eigen::Vector3d::Zero();
    Tally best_tally;
    // Adaptive stopping (Fischler and Bolles): enough draws that, with the best inlier ratio w
    // seen so far, an all-inlier draw has come up with probability 0.999: log(0.001) / log(1 - w^3).
    int needed = 200;
    for (int iteration = 0; iteration < needed; ++iteration) {
        std::optional<Eigen::Vector3d> p;
        if (iteration % 2 == 0) {
            p = plane_through(pick(), pick(), pick());
        } else {
            const std::size_t first = local() % samples.size();
            p = plane_through(samples[first], near(first), near(first));
        }
        if (!p || !admitted(*p)) continue;  // before its tally: one not admitted is never the support
        Tally t = tally(*p, samples, tolerance_m, best_tally.on);
        if (t.on <= best_tally.on || !t.may_support()) continue;
        // A better support: its least-squares refit on its own inliers, where that is better still.
        const Eigen::Vector3d q = refitted_quickly(*p, samples, tolerance_m);
        if (const Tally tq = tally(q, samples, tolerance_m, t.on); tq.on > t.on && tq.may_support() && admitted(q)) {
            p = q;
            t = tq;
        }
        best = *p;
        best_tally = t;
        const double w = static_cast<double>(t.on) / static_cast<double>(n);
        const double miss = 1.0 - w * w * w;
        if (miss <= 0.0) break;
        // Clamped before the cast: with a tiny inlier ratio the count overflows an int.
        needed = static_cast<int>(std::clamp(std::ceil(std::log(0.001) / std::log(miss)), 10.0, 200.0));
    }
    if (best_tally.on < 3) return plane;

    const Eigen::Vector3d refined = refitted(best, samples, best_tally.on, tolerance_m);
    plane.a = refined[0];
    plane.b = refined[1];
    plane.c = refined[2];
    plane.found = true;
    return plane;
}

SupportPlane fit_parallel_plane(const std::vector<PlaneSample>& samples, int step, const SupportPlane& reference,
                                double tolerance_m, const std::function<bool(const SupportPlane&)>& admits,
                                const std::vector<bool>& interior) {
    if (!reference.found || samples.empty()) return SupportPlane{};
    if (!interior.empty() && interior.size() != samples.size()) {
        throw std::invalid_argument("interior: one flag a sample");
    }
    // Whether p's inliers are a surface: 3 of them interior, and spread off a line. A line of
    // samples at one height (a table's seam, the foot of a box's face seen from the side) lies on a
    // plane parallel to the table too, and a plane through one sample at the reference's normal
    // takes it. A line's samples lie within half a grid cell of it, a spread across it of at most
    // step / sqrt(12) (0.29 step); two rows of samples spread 0.5 step.
    const auto a_surface = [&](const Eigen::Vector3d& p) {
        Eigen::Vector2d sum = Eigen::Vector2d::Zero();
        Eigen::Matrix2d outer = Eigen::Matrix2d::Zero();
        double n = 0.0;
        int inside = 0;
        for (std::size_t i = 0; i < samples.size(); ++i) {
            const PlaneSample& s = samples[i];
            if (side_of(p, s, tolerance_m) != Side::on) continue;
            const Eigen::Vector2d x(s.u, s.v);
            sum += x;
            outer.noalias() += x * x.transpose();
            n += 1.0;
            inside += interior.empty() || interior[i] ? 1 : 0;
        }
        if (inside < 3) return false;
        const Eigen::Vector2d mean = sum / n;
        const Eigen::Matrix2d covariance = outer / n - mean * mean.transpose();
        const double least =
            Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(covariance, Eigen::EigenvaluesOnly).eigenvalues()[0];
        return least >= (step / 3.0) * (step / 3.0);
    };
    // A plane parallel to the reference is the reference's (a, b, c) scaled: 1 / z scales with
    // the inverse of the plane's distance from the camera along the same normal.
    const Eigen::Vector3d parallel(reference.a, reference.b, reference.c);
    std::vector<bool> on_a_plane_tried(samples.size(), false);
    Eigen::Vector3d best = Eigen::Vector3d::Zero();
    Tally best_tally;
    for (std::size_t i = 0; i < samples.size(); ++i) {
        if (on_a_plane_tried[i]) continue;  // its plane lies within the tolerance of one tried
        const PlaneSample& s = samples[i];
        const double w_reference = parallel[0] * s.u + parallel[1] * s.v + parallel[2];
        if (!(w_reference > 0.0)) continue;  // its ray meets the reference behind the camera
        const Eigen::Vector3d p = parallel * (s.w / w_reference);
        Tally t;
        for (std::size_t j = 0; j < samples.size(); ++j) {
            const Side side = side_of(p, samples[j], tolerance_m);
            if (side == Side::on) on_a_plane_tried[j] = true;
            t.on += side == Side::on ? 1 : 0;
            t.behind += side == Side::behind ? 1 : 0;
        }
        if (t.on <= best_tally.on || !t.may_support() || !a_surface(p)) continue;
        // Its inliers' own plane must be admitted too: across a floor that tilts too far (15 degrees
        // from the table), the parallel plane's inliers are a band, whose own plane tilts as the floor.
        if (admits && !admits(as_plane(refitted(p, samples, t.on, tolerance_m)))) continue;
        best = p;
        best_tally = t;
    }
    if (best_tally.on < 3) return SupportPlane{};
    // Each refit holds more samples than the plane before it, so this ends.
    for (;;) {
        const Eigen::Vector3d q = refitted(best, samples, best_tally.on, tolerance_m);
        const Tally t = tally(q, samples, tolerance_m, best_tally.on);
        if (t.on <= best_tally.on || !t.may_support() || (admits && !admits(as_plane(q)))) break;
        best = q;
        best_tally = t;
    }
    return as_plane(best);
}

SupportPlane fit_support_plane(const DepthView& depth, double tolerance_m,
                               const std::function<bool(const SupportPlane&)>& admits) {
    const int step = support_grid_step(depth.rows, depth.cols);
    std::vector<PlaneSample> samples;
    samples.reserve(static_cast<std::size_t>((depth.rows / step + 1) * (depth.cols / step + 1)));
    for (int r = step / 2; r < depth.rows; r += step) {
        for (int c = step / 2; c < depth.cols; c += step) {
            const double z = depth.at(r, c);
            if (valid_depth(z)) {
                const double w = 1.0 / z;
                samples.push_back({static_cast<double>(c), static_cast<double>(r), w, 1.0 / w});
            }
        }
    }
    return fit_support_plane(samples, step, tolerance_m, admits);
}

}  // namespace graspfind
