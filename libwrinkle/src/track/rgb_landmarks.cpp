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
       << " full-image searches, " << boxSearches << " crop searches, " << tracked << " tracked boxes, " << lost
       << " lost), " << (frames ? 1000.0 * seconds / frames : 0.0) << " ms/frame";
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
    bool searched = true;  // the detector searched for the face (its faceBox is in its own convention)
    if (haveBox_ && !periodic && opt_.trackBox && haveRelation_) {
        const cv::Vec4f& r = faceFromLandmarks_;
        const cv::Rect2f faceBox(box_.x + r[0] * box_.width, box_.y + r[1] * box_.height, r[2] * box_.width,
                                 r[3] * box_.height);
        lm = detector_->detectInBox(frame.rgb, faceBox);
        if (lm.found()) {
            float w0 = 1e9f, w1 = -1e9f;
            for (const auto& p : lm.points) w0 = std::min(w0, p.x), w1 = std::max(w1, p.x);
            const double ratio = (w1 - w0) / std::max(1.0f, box_.width);
            if (ratio > opt_.maxBoxScaleChange || ratio < 1.0 / opt_.maxBoxScaleChange) {
                lm = FaceLandmarks();
                ++stats_.lost;
            } else {
                ++stats_.tracked;
                searched = false;
            }
        } else {
            ++stats_.lost;
        }
    }
    if (!lm.found() && haveBox_ && !periodic) {
        ++stats_.boxSearches;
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
    haveBox_ = box_.width > 1 && box_.height > 1;
    if (searched && haveBox_ && lm.faceBox.width > 0) {
        const cv::Rect2f fb(lm.faceBox.x + offset.x, lm.faceBox.y + offset.y, lm.faceBox.width, lm.faceBox.height);
        faceFromLandmarks_ = cv::Vec4f((fb.x - box_.x) / box_.width, (fb.y - box_.y) / box_.height, fb.width / box_.width,
                                       fb.height / box_.height);
        haveRelation_ = true;
    }
    ++stats_.found;
    return true;
}

}  // namespace wrinkle
