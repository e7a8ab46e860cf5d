#include "graspfind/support_plane.hpp"

#include "graspfind/depth.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

namespace graspfind {
namespace {

struct Sample {
    double u, v, w;  // w = 1 / z
    double z;        // 1 / w, kept: the inlier test reads it on every draw
};

// The plane through three samples, or none when they are collinear in (u, v).
std::optional<Eigen::Vector3d> plane_through(const Sample& s0, const Sample& s1, const Sample& s2) {
    Eigen::Matrix3d a;
    a << s0.u, s0.v, 1.0, s1.u, s1.v, 1.0, s2.u, s2.v, 1.0;
    if (std::abs(a.determinant()) < 1e-9) return std::nullopt;
    return Eigen::Vector3d(a.partialPivLu().solve(Eigen::Vector3d(s0.w, s1.w, s2.w)));
}

bool inlier(const Eigen::Vector3d& p, const Sample& s, double tolerance_m) {
    const double w = p[0] * s.u + p[1] * s.v + p[2];
    return w > 0.0 && std::abs(1.0 / w - s.z) <= tolerance_m;
}

//! The spacing of fit_support_plane's sample grid: about 1500 pixels over the image.
int support_grid_step(int rows, int cols) {
    return std::max(1, static_cast<int>(std::sqrt(static_cast<double>(rows) * cols / 1500.0)));
}

}  // namespace

SupportPlane fit_support_plane(const DepthView& depth, double tolerance_m) {
    const int step = support_grid_step(depth.rows, depth.cols);
    std::vector<Sample> samples;
    for (int r = step / 2; r < depth.rows; r += step) {
        for (int c = step / 2; c < depth.cols; c += step) {
            const double z = depth.at(r, c);
            if (valid_depth(z)) {
                const double w = 1.0 / z;
                samples.push_back({static_cast<double>(c), static_cast<double>(r), w, 1.0 / w});
            }
        }
    }
    SupportPlane plane;
    if (samples.size() < 3) return plane;

    std::mt19937 rng(20261214u);  // fixed: the same frame always gives the same plane
    const auto pick = [&] { return samples[rng() % samples.size()]; };
    Eigen::Vector3d best = Eigen::Vector3d::Zero();
    std::size_t best_inliers = 0;
    // Adaptive stopping (Fischler and Bolles): enough draws that, with the best inlier ratio w
    // seen so far, an all-inlier draw has come up with probability 0.999: log(0.001) / log(1 - w^3).
    int needed = 200;
    for (int iteration = 0; iteration < needed; ++iteration) {
        const auto p = plane_through(pick(), pick(), pick());
        if (!p) continue;
        // Counted until the rest could no longer beat the best: only a better count is kept.
        std::size_t inliers = 0;
        for (std::size_t k = 0; k < samples.size() && inliers + (samples.size() - k) > best_inliers; ++k) {
            inliers += inlier(*p, samples[k], tolerance_m) ? 1 : 0;
        }
        if (inliers > best_inliers) {
            best_inliers = inliers;
            best = *p;
            const double w = static_cast<double>(inliers) / static_cast<double>(samples.size());
            const double miss = 1.0 - w * w * w;
            if (miss <= 0.0) break;
            // Clamped before the cast: with a tiny inlier ratio the count overflows an int.
            needed = static_cast<int>(std::clamp(std::ceil(std::log(0.001) / std::log(miss)), 10.0, 200.0));
        }
    }
    if (best_inliers < std::max<std::size_t>(3, samples.size() / 4)) return plane;

    // Least squares on the inliers of the best hypothesis.
    Eigen::MatrixX3d a(static_cast<Eigen::Index>(best_inliers), 3);
    Eigen::VectorXd w(static_cast<Eigen::Index>(best_inliers));
    Eigen::Index row = 0;
    for (const Sample& s : samples) {
        if (!inlier(best, s, tolerance_m)) continue;
        a.row(row) << s.u, s.v, 1.0;
        w[row++] = s.w;
    }
    const Eigen::Vector3d refined = a.topRows(row).colPivHouseholderQr().solve(w.head(row));
    plane.a = refined[0];
    plane.b = refined[1];
    plane.c = refined[2];
    plane.found = true;
    return plane;
}

}  // namespace graspfind
