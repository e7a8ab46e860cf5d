#include "graspfind/batch.hpp"

#include "graspfind/geometry.hpp"

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>

namespace graspfind {

void check_threads(int threads) {
    if (threads < 1 || threads > kMaxBatchThreads) {
        throw std::invalid_argument("threads: must be between 1 and " + std::to_string(kMaxBatchThreads) + ", got " +
                                    std::to_string(threads));
    }
}

void for_each_frame(std::size_t count, int threads, const std::function<void(std::size_t, Workspace&)>& job) {
    check_threads(threads);
    std::atomic<std::size_t> next{0};
    std::atomic<bool> failed{false};
    std::mutex failure_mutex;
    std::size_t failed_index = count;
    std::exception_ptr failure;

    const auto work = [&] {
        Workspace& workspace = thread_workspace();
        while (!failed.load(std::memory_order_relaxed)) {
            const std::size_t i = next.fetch_add(1);
            if (i >= count) return;
            try {
                job(i, workspace);
            } catch (...) {
                const std::lock_guard<std::mutex> lock(failure_mutex);
                if (i < failed_index) failed_index = i, failure = std::current_exception();
                failed.store(true, std::memory_order_relaxed);
            }
        }
    };

    const std::size_t extra = std::min(static_cast<std::size_t>(threads), count) - (count > 0 ? 1 : 0);
    std::vector<std::thread> pool;
    pool.reserve(extra);
    try {
        for (std::size_t t = 0; t < extra; ++t) pool.emplace_back(work);
    } catch (...) {  // a thread could not start: stop the others before anything unwinds
        failed.store(true);
        for (std::thread& t : pool) t.join();
        throw;
    }
    work();
    for (std::thread& t : pool) t.join();
    if (failure) std::rethrow_exception(failure);
}

std::vector<std::vector<Grasp>> find_grasp_batch(const std::vector<BatchFrame>& frames, const Config& config,
                                                 int n_best, int threads, std::vector<Explanation>* explanations) {
    check_threads(threads);
    if (n_best < 1) throw std::invalid_argument("n_best: must be at least 1, got " + std::to_string(n_best));
    for (std::size_t i = 0; i < frames.size(); ++i) {
        const BatchFrame& f = frames[i];
        try {
            check_inputs(f.depth, f.rgb, f.camera, config);
            if (f.camera_pose) {
                if (!f.camera) throw std::invalid_argument("camera_pose: needs a camera (the poses come from it)");
                check_rigid(*f.camera_pose, "camera_pose");
            }
        } catch (const std::invalid_argument& e) {
            throw std::invalid_argument("frame " + std::to_string(i) + ": " + e.what());
        }
    }
    std::vector<std::vector<Grasp>> results(frames.size());
    if (explanations) explanations->assign(frames.size(), Explanation{});
    for_each_frame(frames.size(), threads, [&](std::size_t i, Workspace& workspace) {
        const BatchFrame& f = frames[i];
        Explanation* explanation = explanations ? &(*explanations)[i] : nullptr;
        results[i] = find_grasp(f.depth, f.rgb, f.camera, config, n_best, workspace, explanation);
        if (f.camera_pose) attach_world_poses(results[i], *f.camera_pose);
    });
    return results;
}

}  // namespace graspfind
