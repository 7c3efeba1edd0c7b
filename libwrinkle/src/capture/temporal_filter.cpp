#include "wrinkle/capture/temporal_filter.hpp"

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <algorithm>
#include <vector>

#include "wrinkle/error.hpp"

namespace wrinkle {

TemporalDepthFilter::TemporalDepthFilter(const TemporalFilterOptions& o) : opt_(o) {
    if (o.frames < 1) throw InvalidInputError("temporal filter: frames must be >= 1");
    if (!(o.decay > 0)) throw InvalidInputError("temporal filter: decay must be > 0");
    if (o.frames > 64) throw InvalidInputError("temporal filter: at most 64 frames");
}

void TemporalDepthFilter::add(const cv::Mat& depth) {
    if (depth.empty() || depth.type() != CV_32FC1)
        throw InvalidInputError("temporal filter: depth must be a non-empty CV_32FC1 image");
    if (static_cast<int>(ring_.size()) != opt_.frames) ring_.assign(opt_.frames, cv::Mat()), count_ = 0;
    if (count_ > 0 && age(0).size() != depth.size()) count_ = 0;
    head_ = (head_ + 1) % static_cast<int>(ring_.size());
    depth.copyTo(ring_[head_]);  // reuses the slot's buffer
    count_ = std::min(count_ + 1, opt_.frames);
}

// Writes the smoothed pixels of `roi` into out at (x - ox, y - oy).
void TemporalDepthFilter::smooth(const cv::Rect& roi, cv::Mat& out, int ox, int oy) const {
    const int n = count_;
    float wts[64];
    for (int a = 0; a < n && a < 64; ++a) wts[a] = static_cast<float>(std::pow(opt_.decay, a));
    const float gate = opt_.maxDeviation > 0 ? static_cast<float>(opt_.maxDeviation) : 1e30f;
    const float* rows[64];
    for (int y = roi.y; y < roi.y + roi.height; ++y) {
        for (int a = 0; a < n; ++a) rows[a] = age(a).ptr<float>(y);
        float* o = out.ptr<float>(y - oy) - ox;
        for (int x = roi.x; x < roi.x + roi.width; ++x) {
            const float z0 = rows[0][x];
            float ref = z0;
            if (!(z0 > 0)) {
                o[x] = 0;
                if (!opt_.fillHoles) continue;
                ref = 0;
                for (int a = 1; a < n && ref == 0; ++a)
                    if (rows[a][x] > 0) ref = rows[a][x];
                if (ref == 0) continue;
            }
            float sw = 0, sz = 0;
            for (int a = 0; a < n; ++a) {
                const float z = rows[a][x];
                if (z > 0 && std::abs(z - ref) <= gate) sw += wts[a], sz += wts[a] * z;
            }
            o[x] = sw > 0 ? sz / sw : 0.f;
        }
    }
}

cv::Mat TemporalDepthFilter::push(const cv::Mat& depth, const cv::Rect& roiIn) {
    add(depth);
    cv::Mat out = age(0).clone();
    const cv::Rect all(0, 0, depth.cols, depth.rows);
    const cv::Rect roi = roiIn.area() > 0 ? (roiIn & all) : all;
    if (count_ > 1 && opt_.frames <= 64) smooth(roi, out, 0, 0);
    return bilateral(out);
}

cv::Mat TemporalDepthFilter::pushCropped(const cv::Mat& depth, const cv::Rect& roiIn) {
    add(depth);
    const cv::Rect all(0, 0, depth.cols, depth.rows);
    const cv::Rect roi = roiIn.area() > 0 ? (roiIn & all) : all;
    cv::Mat out;
    if (count_ > 1 && opt_.frames <= 64) {
        out.create(roi.size(), CV_32F);
        smooth(roi, out, roi.x, roi.y);
    } else {
        out = age(0)(roi).clone();
    }
    return bilateral(out);
}

cv::Mat TemporalDepthFilter::bilateral(const cv::Mat& out) const {
    if (!(opt_.bilateralSigmaSpace > 0)) return out;
    cv::Mat f;
    const int d = static_cast<int>(std::ceil(2 * opt_.bilateralSigmaSpace)) * 2 + 1;
    cv::bilateralFilter(out, f, d, opt_.bilateralSigmaDepth, opt_.bilateralSigmaSpace);
    f.setTo(0, out <= 0);  // keep holes holes
    return f;
}

}  // namespace wrinkle
