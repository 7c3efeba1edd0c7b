// Facial-feature masks from 68 landmarks (paper 3.2, line removal).
#include "wrinkle/detect/feature_mask.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "wrinkle/error.hpp"

namespace wrinkle {

std::string featureName(FacialFeature f) {
    switch (f) {
        case FacialFeature::Brows: return "brows";
        case FacialFeature::Eyes: return "eyes";
        case FacialFeature::Nose: return "nose";
        case FacialFeature::Mouth: return "mouth";
        default: return "none";
    }
}

namespace {

cv::Point2f mean(const std::vector<cv::Point2f>& pts, int from, int to) {
    cv::Point2f s(0, 0);
    for (int i = from; i <= to; ++i) s += pts[static_cast<size_t>(i)];
    return s * (1.0f / static_cast<float>(to - from + 1));
}

std::vector<cv::Point> hullOf(const std::vector<cv::Point2f>& pts) {
    std::vector<cv::Point> ip;
    ip.reserve(pts.size());
    for (const auto& p : pts) ip.emplace_back(cvRound(p.x), cvRound(p.y));
    std::vector<cv::Point> hull;
    cv::convexHull(ip, hull);
    return hull;
}

// Sets `labels` to `value` where still None and within `radius` px of `polygon`.
void growInto(cv::Mat& labels, const std::vector<cv::Point>& polygon, double radius, uchar value) {
    if (polygon.empty()) return;
    const int r = static_cast<int>(std::ceil(std::max(0.0, radius))) + 1;
    cv::Rect box = cv::boundingRect(polygon);
    box.x -= r;
    box.y -= r;
    box.width += 2 * r;
    box.height += 2 * r;
    box &= cv::Rect(0, 0, labels.cols, labels.rows);
    if (box.empty()) return;
    // Polygon in ROI coordinates; distance to it via a distance transform.
    std::vector<cv::Point> local;
    for (const auto& p : polygon) local.emplace_back(p.x - box.x, p.y - box.y);
    cv::Mat outside(box.size(), CV_8U, cv::Scalar(255));
    cv::fillConvexPoly(outside, local, cv::Scalar(0));
    cv::Mat dist;
    cv::distanceTransform(outside, dist, cv::DIST_L2, cv::DIST_MASK_PRECISE);
    cv::Mat roi = labels(box);
    for (int y = 0; y < box.height; ++y) {
        const float* d = dist.ptr<float>(y);
        uchar* l = roi.ptr<uchar>(y);
        for (int x = 0; x < box.width; ++x)
            if (l[x] == 0 && d[x] <= radius) l[x] = value;
    }
}

}  // namespace

FeatureMasks buildFeatureMasks(const FaceLandmarks& lm, cv::Size size, const FeatureMaskOptions& o) {
    if (!lm.found()) throw InvalidInputError("buildFeatureMasks: no landmarks (" + lm.reason + ")");
    if (size.width <= 0 || size.height <= 0) throw InvalidInputError("buildFeatureMasks: empty image size");
    for (double v : {o.margin, o.eyeMargin, o.mouthMargin, o.browDepth, o.foreheadHeight, o.faceInset})
        if (!std::isfinite(v) || v < 0) throw InvalidInputError("buildFeatureMasks: margins and heights must be finite and >= 0");
    const auto& P = lm.points;
    FeatureMasks m;
    m.faceWidth = lm.faceWidth();
    const double fw = m.faceWidth;
    m.labels = cv::Mat::zeros(size, CV_8U);
    m.face = cv::Mat::zeros(size, CV_8U);

    // Face area: jaw outline + forehead (brows moved up by foreheadHeight x brow-to-nose-base).
    const cv::Point2f browMid = mean(P, 17, 26);
    const cv::Point2f up = (browMid - P[33]) * static_cast<float>(o.foreheadHeight);
    for (int i = 0; i <= 16; ++i) m.faceOutline.emplace_back(cvRound(P[static_cast<size_t>(i)].x), cvRound(P[static_cast<size_t>(i)].y));
    auto addUp = [&](const cv::Point2f& p) { m.faceOutline.emplace_back(cvRound(p.x + up.x), cvRound(p.y + up.y)); };
    addUp(P[16]);
    for (int i = 26; i >= 17; --i) addUp(P[static_cast<size_t>(i)]);
    addUp(P[0]);
    {
        std::vector<std::vector<cv::Point>> polys{m.faceOutline};
        cv::fillPoly(m.face, polys, cv::Scalar(255));
        const int inset = static_cast<int>(std::round(o.faceInset * fw));
        if (inset > 0) {
            // Erode through the distance to the outside (exact Euclidean inset), within the outline's box.
            cv::Rect box = cv::boundingRect(m.faceOutline);
            box = cv::Rect(box.x - 1, box.y - 1, box.width + 2, box.height + 2) & cv::Rect(0, 0, size.width, size.height);
            if (!box.empty()) {
                cv::Mat padded;
                cv::copyMakeBorder(m.face(box), padded, 1, 1, 1, 1, cv::BORDER_CONSTANT, cv::Scalar(0));
                cv::Mat dist;
                cv::distanceTransform(padded, dist, cv::DIST_L2, cv::DIST_MASK_PRECISE);
                cv::Mat inner = dist(cv::Rect(1, 1, box.width, box.height)) > static_cast<float>(inset);
                inner.copyTo(m.face(box));
            }
        }
    }

    // Features: mouth and nose first, then eyes and brows (first label wins).
    const auto range = [&](int a, int b) { return std::vector<cv::Point2f>(P.begin() + a, P.begin() + b + 1); };
    auto& mouth = m.polygons[static_cast<size_t>(FacialFeature::Mouth)];
    mouth.push_back(hullOf(range(48, 59)));
    auto& nose = m.polygons[static_cast<size_t>(FacialFeature::Nose)];
    nose.push_back(hullOf(range(27, 35)));
    // Philtrum (nose base to the upper lip's centre) belongs to the mouth area.
    std::vector<cv::Point2f> philtrum = range(31, 35);
    for (int i : {50, 51, 52}) philtrum.push_back(P[static_cast<size_t>(i)]);
    mouth.push_back(hullOf(philtrum));
    // Eyes: the eye outline stretched up and down (eyelid folds) but not sideways,
    // so that crow's feet at the outer corners stay searchable.
    auto& eyes = m.polygons[static_cast<size_t>(FacialFeature::Eyes)];
    const cv::Point2f upDir = (browMid - P[33]) * (1.0f / std::max(1e-6f, static_cast<float>(cv::norm(browMid - P[33]))));
    for (int e0 : {36, 42}) {
        std::vector<cv::Point2f> pts = range(e0, e0 + 5);
        for (int i = 0; i < 6; ++i) {
            const cv::Point2f p = P[static_cast<size_t>(e0 + i)];
            pts.push_back(p + upDir * static_cast<float>(o.eyeMargin * fw));
            pts.push_back(p - upDir * static_cast<float>(0.7 * o.eyeMargin * fw));
        }
        eyes.push_back(hullOf(pts));
    }
    auto& brows = m.polygons[static_cast<size_t>(FacialFeature::Brows)];
    for (int side = 0; side < 2; ++side) {
        const int b0 = side == 0 ? 17 : 22, e0 = side == 0 ? 36 : 42;
        const cv::Point2f eye = mean(P, e0, e0 + 5);
        std::vector<cv::Point2f> pts = range(b0, b0 + 4);
        for (int i = 0; i < 5; ++i) {
            const cv::Point2f b = P[static_cast<size_t>(b0 + i)];
            pts.push_back(b + (eye - b) * static_cast<float>(o.browDepth));
        }
        brows.push_back(hullOf(pts));
    }
    for (const auto& poly : mouth) growInto(m.labels, poly, o.mouthMargin * fw, static_cast<uchar>(FacialFeature::Mouth));
    for (const auto& poly : nose) growInto(m.labels, poly, o.margin * fw, static_cast<uchar>(FacialFeature::Nose));
    for (const auto& poly : eyes) growInto(m.labels, poly, o.eyeCornerMargin * fw, static_cast<uchar>(FacialFeature::Eyes));
    for (const auto& poly : brows) growInto(m.labels, poly, o.margin * fw, static_cast<uchar>(FacialFeature::Brows));
    return m;
}

}  // namespace wrinkle
