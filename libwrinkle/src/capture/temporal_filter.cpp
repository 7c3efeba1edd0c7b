#include "wrinkle/capture/temporal_filter.hpp"

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "wrinkle/error.hpp"

namespace wrinkle {

TemporalDepthFilter::TemporalDepthFilter(const TemporalFilterOptions& o) : opt_(o) {
    if (o.frames < 1) throw InvalidInputError("temporal filter: frames must be >= 1");
    if (!(o.decay > 0)) throw InvalidInputError("temporal filter: decay must be > 0");
}

cv::Mat TemporalDepthFilter::push(const cv::Mat& depth, const cv::Rect& roiIn) {
    if (depth.empty() || depth.type() != CV_32FC1)
        throw InvalidInputError("temporal filter: depth must be a non-empty CV_32FC1 image");
    if (!history_.empty() && history_.front().size() != depth.size()) history_.clear();
    history_.push_front(depth.clone());
    while (static_cast<int>(history_.size()) > opt_.frames) history_.pop_back();
    cv::Mat out = history_.front().clone();
    const int n = static_cast<int>(history_.size());
    if (n > 1) {
        const cv::Rect all(0, 0, depth.cols, depth.rows);
        const cv::Rect roi = roiIn.area() > 0 ? (roiIn & all) : all;
        std::vector<float> wts(n);
        for (int a = 0; a < n; ++a) wts[a] = static_cast<float>(std::pow(opt_.decay, a));
        const float gate = opt_.maxDeviation > 0 ? static_cast<float>(opt_.maxDeviation) : 1e30f;
        std::vector<const float*> rows(n);
        for (int y = roi.y; y < roi.y + roi.height; ++y) {
            for (int a = 0; a < n; ++a) rows[a] = history_[a].ptr<float>(y);
            float* o = out.ptr<float>(y);
            for (int x = roi.x; x < roi.x + roi.width; ++x) {
                const float z0 = rows[0][x];
                float ref = z0;
                if (!(z0 > 0)) {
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
                if (sw > 0) o[x] = sz / sw;
            }
        }
    }
    if (opt_.bilateralSigmaSpace > 0) {
        cv::Mat f;
        const int d = static_cast<int>(std::ceil(2 * opt_.bilateralSigmaSpace)) * 2 + 1;
        cv::bilateralFilter(out, f, d, opt_.bilateralSigmaDepth, opt_.bilateralSigmaSpace);
        f.setTo(0, out <= 0);  // keep holes holes
        out = f;
    }
    return out;
}

}  // namespace wrinkle
