// Private helper of the geometry and exemplar modules: a tiny parallel-for over
// index ranges with std::thread (static chunking, deterministic output when the
// body writes only to its own indices).
#pragma once

#include <algorithm>
#include <exception>
#include <functional>
#include <thread>
#include <vector>

namespace wrinkle::detail {

/// Number of threads to use for `requested` (0 = hardware concurrency, at least 1).
inline int resolveThreads(int requested) {
    if (requested > 0) return requested;
    const unsigned hw = std::thread::hardware_concurrency();
    return hw == 0 ? 1 : static_cast<int>(hw);
}

/// Calls body(begin, end) on disjoint chunks of [0, n) from up to `threads`
/// threads; rethrows the first exception after all threads joined.
inline void parallelRanges(long long n, int threads, const std::function<void(long long, long long)>& body) {
    threads = static_cast<int>(std::max<long long>(1, std::min<long long>(resolveThreads(threads), n)));
    if (threads <= 1 || n < 2) {
        if (n > 0) body(0, n);
        return;
    }
    // Interleaved chunks balance work whose cost varies along the range (e.g. image rows).
    const long long chunk = std::max<long long>(1, n / (static_cast<long long>(threads) * 8));
    std::vector<std::thread> pool;
    std::vector<std::exception_ptr> errors(threads);
    for (int t = 0; t < threads; ++t) {
        pool.emplace_back([&, t] {
            try {
                for (long long b = t * chunk; b < n; b += chunk * threads) body(b, std::min(n, b + chunk));
            } catch (...) {
                errors[t] = std::current_exception();
            }
        });
    }
    for (auto& th : pool) th.join();
    for (auto& e : errors)
        if (e) std::rethrow_exception(e);
}

}  // namespace wrinkle::detail
