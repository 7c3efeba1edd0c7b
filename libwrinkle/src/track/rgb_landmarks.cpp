// Landmarks from the RGB frame on a tracked face box (track/rgb_landmarks.hpp).
#include "wrinkle/track/rgb_landmarks.hpp"

#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

#include "wrinkle/error.hpp"

namespace wrinkle {

std::string RgbLandmarkStats::report() const {
    std::ostringstream os;
    os.setf(std::ios::fixed);
    os.precision(1);
    os << "landmarks on " << found << " of " << frames << " frames (" << noRgb << " without rgb, " << fullSearches
       << " full-image searches), " << (frames ? 1000.0 * seconds / frames : 0.0) << " ms/frame";
    return os.str();
}

RgbLandmarker::RgbLandmarker(std::unique_ptr<LandmarkDetector> detector, const RgbLandmarkOptions& options)
    : detector_(std::move(detector)), opt_(options) {
    if (!detector_) throw InvalidInputError("RgbLandmarker: no landmark detector");
}

RgbLandmarker::~RgbLandmarker() = default;

bool RgbLandmarker::annotate(Frame& frame) {
    ++stats_.frames;
    frame.landmarks.clear();
    reason_.clear();
    if (!frame.ok() || frame.rgb.empty()) {
        ++stats_.noRgb;
        reason_ = frame.ok() ? "no rgb image" : "frame not ok";
        haveBox_ = false;
        return false;
    }
    const auto t0 = std::chrono::steady_clock::now();
    const cv::Rect full(0, 0, frame.rgb.cols, frame.rgb.rows);
    FaceLandmarks lm;
    cv::Point2f offset(0, 0);
    const bool periodic = opt_.redetectEvery > 0 && stats_.frames % opt_.redetectEvery == 0;
    if (haveBox_ && !periodic) {
        const float mx = static_cast<float>(opt_.boxMargin) * box_.width, my = static_cast<float>(opt_.boxMargin) * box_.height;
        const cv::Rect crop = cv::Rect(cv::Rect2f(box_.x - mx, box_.y - my, box_.width + 2 * mx, box_.height + 2 * my)) & full;
        if (crop.width > 32 && crop.height > 32) {
            lm = detector_->detect(frame.rgb(crop));
            offset = cv::Point2f(static_cast<float>(crop.x), static_cast<float>(crop.y));
        }
    }
    if (!lm.found()) {
        ++stats_.fullSearches;
        lm = detector_->detect(frame.rgb);
        offset = cv::Point2f(0, 0);
    }
    stats_.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!lm.found()) {
        reason_ = lm.reason.empty() ? "no face found" : lm.reason;
        haveBox_ = false;
        return false;
    }
    float x0 = 1e9f, y0 = 1e9f, x1 = -1e9f, y1 = -1e9f;
    const double nan = std::numeric_limits<double>::quiet_NaN();
    frame.landmarks.resize(lm.points.size());
    for (size_t i = 0; i < lm.points.size(); ++i) {
        const cv::Point2f p = lm.points[i] + offset;
        x0 = std::min(x0, p.x), y0 = std::min(y0, p.y), x1 = std::max(x1, p.x), y1 = std::max(y1, p.y);
        frame.landmarks[i] = (i < 17 && !opt_.useJawContour) ? Eigen::Vector2d(nan, nan) : Eigen::Vector2d(p.x, p.y);
    }
    box_ = cv::Rect2f(x0, y0, x1 - x0, y1 - y0);
    haveBox_ = true;
    ++stats_.found;
    return true;
}

}  // namespace wrinkle
