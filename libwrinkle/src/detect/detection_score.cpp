// Recall / precision of wrinkle regions against ground truth.
#include "wrinkle/detect/detection_score.hpp"

#include <opencv2/imgproc.hpp>
#include <sstream>

#include "wrinkle/error.hpp"

namespace wrinkle {

std::string DetectionScore::report() const {
    std::ostringstream s;
    s.precision(3);
    s << "recall " << recall << " (" << found << "/" << wrinkles << " wrinkles), precision " << precision
      << " (region area " << regionArea << " px), mask precision " << maskPrecision;
    return s.str();
}

DetectionScore scoreDetection(const DetectResult& result, const std::vector<TruthWrinkle>& truth, const cv::Mat& truthMask,
                              const DetectionScoreOptions& o) {
    const cv::Size size = result.imageSize;
    if (size.width <= 0 || size.height <= 0) throw InvalidInputError("scoreDetection: result has no image size");
    if (!truthMask.empty() && (truthMask.size() != size || truthMask.type() != CV_8UC1))
        throw InvalidInputError("scoreDetection: truth mask must be CV_8U of the image's size");
    const cv::Rect image(0, 0, size.width, size.height);
    cv::Mat regions = cv::Mat::zeros(size, CV_8U), truthArea = cv::Mat::zeros(size, CV_8U);
    for (const auto& r : result.regions)
        if (!o.autoRegionsOnly || r.source == "auto") regions(r.box & image).setTo(255);
    const int g = o.neighbourhood;
    for (const auto& t : truth) {
        const cv::Rect b = cv::Rect(t.box.x - g, t.box.y - g, t.box.width + 2 * g, t.box.height + 2 * g) & image;
        if (!b.empty()) truthArea(b).setTo(255);
    }
    DetectionScore s;
    for (const auto& t : truth) {
        int visible = 0, inside = 0;
        for (const auto& p : t.centreline) {
            const cv::Point q(cvRound(p.x), cvRound(p.y));
            if (!image.contains(q)) continue;
            ++visible;
            inside += regions.at<uchar>(q) ? 1 : 0;
        }
        if (visible == 0) continue;
        ++s.wrinkles;
        if (inside >= o.coverFraction * visible) ++s.found;
    }
    s.recall = s.wrinkles ? static_cast<double>(s.found) / s.wrinkles : 1.0;
    s.regionArea = cv::countNonZero(regions);
    s.precision = s.regionArea ? static_cast<double>(cv::countNonZero(regions & truthArea)) / static_cast<double>(s.regionArea) : 1.0;
    if (!truthMask.empty() && !result.wrinkleMask.empty()) {
        cv::Mat near = truthMask != 0;
        const int r = g + 2;
        cv::dilate(near, near, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * r + 1, 2 * r + 1)));
        const int m = cv::countNonZero(result.wrinkleMask);
        s.maskPrecision = m ? static_cast<double>(cv::countNonZero(result.wrinkleMask & near)) / m : 1.0;
    }
    return s;
}

}  // namespace wrinkle
