// Landmarks from the RGB frame on a tracked face box (track/rgb_landmarks.hpp).
#include "wrinkle/track/rgb_landmarks.hpp"

#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <ctime>

#include "wrinkle/error.hpp"

namespace wrinkle {

std::string RgbLandmarkStats::report() const {
    std::ostringstream os;
    os.setf(std::ios::fixed);
    os.precision(1);
    os << "landmarks on " << found << " of " << frames << " frames (" << noRgb << " without rgb, " << fullSearches
       << " full-image searches, " << boxSearches << " crop searches, " << tracked << " tracked boxes, " << lost
       << " lost" << (waited ? ", " + std::to_string(waited) + " waiting for the next search" : std::string())
       << (skipped ? ", " + std::to_string(skipped) + " between shape steps" : std::string()) << "), " << (frames ? 1000.0 * cpuSeconds / frames : 0.0) << " ms/frame CPU (searches "
       << (frames ? 1000.0 * searchCpuSeconds / frames : 0.0) << "), " << (frames ? 1000.0 * seconds / frames : 0.0)
       << " ms/frame wall";
    return os.str();
}

void useDlibLandmarkTerm(TrackerOptions& options, double weight) {
    options.landmarkWeight = weight > 0 ? weight : 0.005;
    options.landmarkBiasFrames = 30;
    options.landmarkHuberPx = 3.0;
}

void useDlibTrackingOptions(DlibLandmarkOptions& options) {
    if (options.cascadeLevels <= 0) options.cascadeLevels = 12;
}

RgbLandmarker::RgbLandmarker(std::unique_ptr<LandmarkDetector> detector, const RgbLandmarkOptions& options)
    : detector_(std::move(detector)), opt_(options) {
    if (!detector_) throw InvalidInputError("RgbLandmarker: no landmark detector");
}

RgbLandmarker::~RgbLandmarker() = default;

namespace {

// A frame of the face that expressions barely move: centre = the mean of the eye
// corners (36, 39, 42, 45) and the nose (27-35), size = the outer eye-corner distance.
bool stableFrame(const std::vector<cv::Point2f>& p, cv::Point2f& centre, float& size) {
    if (p.size() != static_cast<size_t>(kNumFaceLandmarks)) return false;
    centre = cv::Point2f(0, 0);
    int n = 0;
    for (int i : {36, 39, 42, 45, 27, 28, 29, 30, 31, 32, 33, 34, 35}) centre += p[i], ++n;
    centre *= 1.0f / n;
    size = static_cast<float>(cv::norm(p[45] - p[36]));
    return size > 2.0f;
}

double threadCpuSeconds() {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}
}  // namespace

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
    const double c0 = threadCpuSeconds();
    double searchCpu = 0;
    const cv::Rect full(0, 0, frame.rgb.cols, frame.rgb.rows);
    FaceLandmarks lm;
    const bool periodic = opt_.redetectEvery > 0 && stats_.frames % opt_.redetectEvery == 0;
    if (opt_.shapeEvery > 1 && haveBox_ && opt_.trackBox && haveRelation_ && !periodic && ++sinceShape_ < opt_.shapeEvery) {
        ++stats_.skipped;
        reason_ = "landmarks on every " + std::to_string(opt_.shapeEvery) + "th frame";
        return false;
    }
    sinceShape_ = 0;
    bool searched = true;  // the detector searched for the face (its faceBox is in its own convention)
    if (haveBox_ && !periodic && opt_.trackBox && haveRelation_) {
        const cv::Vec4f& r = faceFromLandmarks_;
        const cv::Rect2f faceBox(stableCentre_.x + r[0] * stableSize_, stableCentre_.y + r[1] * stableSize_,
                                 r[2] * stableSize_, r[3] * stableSize_);
        lm = detector_->detectInBox(frame.rgb, faceBox);
        if (lm.found()) {
            cv::Point2f c;
            float size = 0;
            const bool ok = stableFrame(lm.points, c, size);
            const double ratio = size / std::max(1.0f, stableSize_);
            if (!ok || ratio > opt_.maxBoxScaleChange || ratio < 1.0 / opt_.maxBoxScaleChange) {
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
    if (!lm.found() && haveBox_) {  // a search near the last face (periodic, or the tracked box was lost)
        const double s0 = threadCpuSeconds();
        ++stats_.boxSearches;
        const float mx = static_cast<float>(opt_.boxMargin) * box_.width, my = static_cast<float>(opt_.boxMargin) * box_.height;
        const cv::Rect crop = cv::Rect(cv::Rect2f(box_.x - mx, box_.y - my, box_.width + 2 * mx, box_.height + 2 * my)) & full;
        if (crop.width > 32 && crop.height > 32) {
            const double scale = opt_.searchFacePx > 0 ? std::min(1.0, opt_.searchFacePx / std::max(1.0f, box_.width)) : 1.0;
            lm = detector_->detectInRegion(frame.rgb, crop, scale);
        }
        searchCpu += threadCpuSeconds() - s0;
    }
    bool waited = false;
    if (!lm.found() && !haveBox_ && waitFrames_ > 0) {  // no face lately: the next whole-image search is not due yet
        --waitFrames_;
        ++stats_.waited;
        waited = true;
    } else if (!lm.found()) {
        const double s0 = threadCpuSeconds();
        ++stats_.fullSearches;
        lm = detector_->detect(frame.rgb);
        searchCpu += threadCpuSeconds() - s0;
        waitFrames_ = lm.found() ? 0 : std::max(0, opt_.searchRetryFrames - 1);
    }
    stats_.cpuSeconds += threadCpuSeconds() - c0;
    stats_.searchCpuSeconds += searchCpu;
    stats_.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!lm.found()) {
        reason_ = waited ? "no face in the last whole-image search (the next one in " + std::to_string(waitFrames_ + 1) +
                               " frames)"
                 : lm.reason.empty() ? "no face found" : lm.reason;
        haveBox_ = false;
        return false;
    }
    float x0 = 1e9f, y0 = 1e9f, x1 = -1e9f, y1 = -1e9f;
    const double nan = std::numeric_limits<double>::quiet_NaN();
    frame.landmarks.resize(lm.points.size());
    for (size_t i = 0; i < lm.points.size(); ++i) {
        const cv::Point2f p = lm.points[i];
        x0 = std::min(x0, p.x), y0 = std::min(y0, p.y), x1 = std::max(x1, p.x), y1 = std::max(y1, p.y);
        frame.landmarks[i] = (i < 17 && !opt_.useJawContour) ? Eigen::Vector2d(nan, nan) : Eigen::Vector2d(p.x, p.y);
    }
    box_ = cv::Rect2f(x0, y0, x1 - x0, y1 - y0);
    haveBox_ = box_.width > 1 && box_.height > 1;
    const bool stable = stableFrame(lm.points, stableCentre_, stableSize_);
    if (!stable) haveRelation_ = false;
    if (searched && stable && lm.faceBox.width > 0) {
        const cv::Rect2f& fb = lm.faceBox;
        faceFromLandmarks_ = cv::Vec4f((fb.x - stableCentre_.x) / stableSize_, (fb.y - stableCentre_.y) / stableSize_,
                                       fb.width / stableSize_, fb.height / stableSize_);
        haveRelation_ = true;
    }
    ++stats_.found;
    return true;
}

}  // namespace wrinkle
