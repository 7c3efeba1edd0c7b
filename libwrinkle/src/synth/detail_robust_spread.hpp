// Private: the robust spread 1.4826 * MAD shared by contrast normalization
// (synthesize.cpp) and light estimation (light.cpp).
#pragma once

#include <cmath>
#include <cstddef>
#include <vector>
#include <algorithm>

namespace wrinkle::detail {

/// 1.4826 * median absolute deviation of `v` (0 for fewer than 2 values).
inline double robustSpread(std::vector<float> v) {
    if (v.size() < 2) return 0.0;
    auto mid = v.begin() + std::ptrdiff_t(v.size() / 2);
    std::nth_element(v.begin(), mid, v.end());
    const float med = *mid;
    for (float& x : v) x = std::fabs(x - med);
    std::nth_element(v.begin(), mid, v.end());
    return 1.4826 * double(*mid);
}

}  // namespace wrinkle::detail
