#include "wrinkle/capture/face_crop.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <vector>

#include "wrinkle/error.hpp"

namespace wrinkle {

std::string FaceCropResult::report() const {
    std::ostringstream os;
    if (!found) return "face crop: no face (" + std::to_string(pixels) + " head pixels)";
    os << "face crop: box " << box.width << "x" << box.height << " at (" << box.x << "," << box.y << "), nearest "
       << nearestDepth << " m, " << pixels << " pixels";
    return os.str();
}

FaceCropResult cropFace(const cv::Mat& depth, const Intrinsics& k, const FaceCropOptions& o) {
    if (depth.empty() || depth.type() != CV_32FC1) throw InvalidInputError("cropFace: depth must be CV_32FC1 metres");
    FaceCropResult r;
    // Robust nearest depth from a 1 mm histogram.
    const int bins = std::max(1, static_cast<int>((o.maxDepth - o.minDepth) * 1000));
    std::vector<int> hist(bins, 0);
    long total = 0;
    for (int y = 0; y < depth.rows; ++y) {
        const float* row = depth.ptr<float>(y);
        for (int x = 0; x < depth.cols; ++x) {
            const float z = row[x];
            if (z >= o.minDepth && z < o.maxDepth) {
                ++hist[std::min(bins - 1, static_cast<int>((z - o.minDepth) * 1000))];
                ++total;
            }
        }
    }
    if (total < o.minPixels) {
        r.pixels = static_cast<int>(total);
        return r;
    }
    const long target = std::max<long>(1, total / 100);
    long acc = 0;
    int b = 0;
    for (; b < bins; ++b)
        if ((acc += hist[b]) >= std::min<long>(target, 50)) break;
    r.nearestDepth = o.minDepth + b * 1e-3;
    const double zmax = r.nearestDepth + o.headDepthRange;
    // Head blob: samples within the range; its top row and median column.
    std::vector<int> cols;
    int top = -1;
    for (int y = 0; y < depth.rows; ++y) {
        const float* row = depth.ptr<float>(y);
        int inRow = 0;
        for (int x = 0; x < depth.cols; ++x)
            if (row[x] >= r.nearestDepth - 0.01 && row[x] <= zmax) ++inRow, cols.push_back(x);
        if (top < 0 && inRow >= 3) top = y;
    }
    if (cols.size() < static_cast<size_t>(o.minPixels) || top < 0) {
        r.pixels = static_cast<int>(cols.size());
        return r;
    }
    std::nth_element(cols.begin(), cols.begin() + cols.size() / 2, cols.end());
    const int cu = cols[cols.size() / 2];
    const double zc = r.nearestDepth + 0.05;
    const int bw = static_cast<int>(o.headWidth * k.fx / zc), bh = static_cast<int>(o.headHeight * k.fy / zc);
    r.box = cv::Rect(cu - bw / 2, top, bw, bh) & cv::Rect(0, 0, depth.cols, depth.rows);
    r.mask = cv::Mat::zeros(depth.size(), CV_8U);
    for (int y = r.box.y; y < r.box.y + r.box.height; ++y) {
        const float* row = depth.ptr<float>(y);
        unsigned char* m = r.mask.ptr<unsigned char>(y);
        for (int x = r.box.x; x < r.box.x + r.box.width; ++x)
            if (row[x] >= r.nearestDepth - 0.01 && row[x] <= zmax) m[x] = 255, ++r.pixels;
    }
    r.found = r.pixels >= o.minPixels;
    return r;
}

cv::Mat applyCrop(const cv::Mat& depth, const FaceCropResult& crop) {
    cv::Mat out = cv::Mat::zeros(depth.size(), depth.type());
    if (crop.mask.size() == depth.size()) depth.copyTo(out, crop.mask);
    return out;
}

}  // namespace wrinkle
