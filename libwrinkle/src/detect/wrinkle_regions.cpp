// Salient wrinkle region detection, paper section 3.2.
#include "wrinkle/detect/wrinkle_regions.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "wrinkle/detect/shading_edges.hpp"
#include "wrinkle/error.hpp"

namespace wrinkle {

std::string DetectResult::report() const {
    int autoN = 0, userN = 0;
    for (const auto& r : regions) (r.source == "user" ? userN : autoN)++;
    std::map<std::string, int> by;
    for (const auto& l : removedLines) by[l.removedBy]++;
    std::ostringstream s;
    s.precision(3);
    s << regions.size() << " regions (" << autoN << " auto, " << userN << " user), " << keptLines.size() << " lines kept, "
      << removedLines.size() << " removed";
    if (!by.empty()) {
        s << " (";
        bool first = true;
        for (const auto& [k, v] : by) {
            s << (first ? "" : ", ") << k << " " << v;
            first = false;
        }
        s << ")";
    }
    s << ", " << edges.count << " edge points, eps " << edges.epsilon << ", " << seconds << " s";
    if (!reason.empty()) s << "; " << reason;
    return s.str();
}

namespace {

using Clock = std::chrono::steady_clock;

void validateOptions(const DetectOptions& o, cv::Size size) {
    if (!std::isfinite(o.minLineLengthFace) || o.minLineLengthFace < 0 || o.minLineLengthFloor < 1)
        throw InvalidInputError("detect: minLineLengthFace must be >= 0 and minLineLengthFloor >= 1");
    if (!std::isfinite(o.clusterDistance) || !std::isfinite(o.clusterDistanceFace) || o.clusterDistanceFace < 0)
        throw InvalidInputError("detect: cluster distance must be finite and >= 0");
    if (!std::isfinite(o.regionMargin) || !std::isfinite(o.regionMarginFace) || o.regionMarginFace < 0)
        throw InvalidInputError("detect: region margin must be finite and >= 0");
    if (!(o.localWindowFace >= 0) || !std::isfinite(o.localWindowFace)) throw InvalidInputError("detect: localWindowFace must be finite and >= 0");
    if (!(o.minLineContrast >= 0) || !std::isfinite(o.minLineContrast) || !(o.faintElongation >= 0))
        throw InvalidInputError("detect: minLineContrast and faintElongation must be >= 0");
    if (!(o.clusterMaxAngleDeg >= 0) || !std::isfinite(o.clusterMaxAngleDeg))
        throw InvalidInputError("detect: clusterMaxAngleDeg must be finite and >= 0");
    if (o.neighbourhood < 0 || o.neighbourhood > 1000) throw InvalidInputError("detect: neighbourhood must be in [0, 1000] px");
    if (!o.excludeMask.empty() && (o.excludeMask.size() != size || o.excludeMask.type() != CV_8UC1))
        throw InvalidInputError("detect: exclude mask is " + std::to_string(o.excludeMask.cols) + "x" +
                                std::to_string(o.excludeMask.rows) + " (need CV_8U, " + std::to_string(size.width) + "x" +
                                std::to_string(size.height) + ")");
    for (const auto& b : o.userBoxes)
        if (b.width <= 0 || b.height <= 0) throw InvalidInputError("detect: user boxes need positive width and height");
    if (!o.shading.empty() && (o.shading.size() != size || o.shading.type() != CV_32FC1))
        throw InvalidInputError("detect: shading image is " + std::to_string(o.shading.cols) + "x" + std::to_string(o.shading.rows) +
                                " (need CV_32F, " + std::to_string(size.width) + "x" + std::to_string(size.height) + ")");
    if (!(o.maxShadingShare >= 0) || !std::isfinite(o.maxShadingShare) || !(o.shadingSigmaPx > 0) || !std::isfinite(o.shadingSigmaPx))
        throw InvalidInputError("detect: maxShadingShare must be >= 0 and shadingSigmaPx > 0");
    if (!(o.minLineCoherence >= 0) || !std::isfinite(o.minLineCoherence) || !(o.coherenceGradientPx >= 0) ||
        !(o.coherenceIntegratePx > 0) || !std::isfinite(o.coherenceIntegratePx))
        throw InvalidInputError("detect: minLineCoherence and coherenceGradientPx must be >= 0, coherenceIntegratePx > 0");
}

// Mean of strength / epsilon over the line's points (epsilon per pixel when there is a map).
double lineContrast(const EdgeLine& l, const EdgePointResult& e) {
    if (l.points.empty() || e.strength.empty()) return 0;
    double s = 0;
    for (const auto& p : l.points) {
        const double eps = e.epsilonMap.empty() ? e.epsilon : e.epsilonMap.at<float>(p);
        s += e.strength.at<float>(p) / std::max(1e-12, eps);
    }
    return s / static_cast<double>(l.points.size());
}

DetectedRegion regionOf(const std::vector<const EdgeLine*>& lines) {
    DetectedRegion r;
    double sx = 0, sy = 0, ss = 0;
    for (const EdgeLine* l : lines) {
        r.lines++;
        r.pixels += l->length();
        ss += l->meanStrength * l->length();
        // Axial mean of directions: average the doubled angle.
        const double a = 2.0 * l->orientationDeg * M_PI / 180.0;
        sx += l->length() * std::cos(a);
        sy += l->length() * std::sin(a);
        r.longestLine = std::max(r.longestLine, l->extent);
    }
    if (r.pixels > 0) r.meanStrength = ss / r.pixels;
    double deg = 0.5 * std::atan2(sy, sx) * 180.0 / M_PI;
    if (deg < 0) deg += 180.0;
    r.orientationDeg = deg;
    return r;
}

}  // namespace

DetectResult detectWrinkleRegions(const cv::Mat& image, const FaceLandmarks& landmarks, const DetectOptions& o,
                                  const ProgressCallback& progress) {
    const auto t0 = Clock::now();
    if (image.empty()) throw InvalidInputError("detect: empty image");
    const cv::Mat lum = luminance(image);  // validates type
    validateOptions(o, image.size());
    DetectResult res;
    res.imageSize = image.size();
    res.landmarks = landmarks;
    res.wrinkleMask = cv::Mat::zeros(image.size(), CV_8U);
    const cv::Rect imageRect(0, 0, image.cols, image.rows);
    std::vector<cv::Rect> userBoxes;
    for (const auto& b : o.userBoxes) {
        const cv::Rect c = b & imageRect;
        if (c.empty()) throw InvalidInputError("detect: user box lies outside the image");
        userBoxes.push_back(c);
    }
    auto finish = [&]() {
        res.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
        reportProgress(progress, "detect", 1.0);
        return res;
    };
    auto addUserRegions = [&](const std::vector<std::vector<const EdgeLine*>>& perBox) {
        for (size_t i = 0; i < userBoxes.size(); ++i) {
            DetectedRegion r = perBox.empty() ? DetectedRegion{} : regionOf(perBox[i]);
            r.box = userBoxes[i];
            r.source = "user";
            res.regions.push_back(r);
            if (o.fillUserBoxes) res.wrinkleMask(userBoxes[i]).setTo(255);
        }
    };
    if (image.cols < 3 || image.rows < 3) {
        res.reason = "image too small (" + std::to_string(image.cols) + "x" + std::to_string(image.rows) + ", need at least 3x3)";
        res.edges.edges = cv::Mat::zeros(image.size(), CV_8U);
        addUserRegions({});
        return finish();
    }

    // Where to look: the face area (when there are landmarks) plus the user boxes.
    const bool haveFace = landmarks.found();
    const double fw = haveFace ? std::max(1.0, landmarks.faceWidth()) : std::max(image.cols, image.rows) * 0.5;
    res.minLineLengthUsed = o.minLineLength > 0 ? o.minLineLength
                                                : std::max(o.minLineLengthFloor, static_cast<int>(std::lround(o.minLineLengthFace * fw)));
    res.clusterDistanceUsed = o.clusterDistance > 0 ? o.clusterDistance : std::max(4.0, o.clusterDistanceFace * fw);
    res.regionMarginUsed = o.regionMargin >= 0 ? o.regionMargin : o.regionMarginFace * fw;
    cv::Mat searchArea, spreadArea;
    if (haveFace) {
        res.features = buildFeatureMasks(landmarks, image.size(), o.features);
        if (o.restrictToFace) searchArea = res.features.face.clone();
        spreadArea = res.features.face;
    } else if (o.restrictToFace) {
        res.reason = "no automatic regions: no face (" + (landmarks.reason.empty() ? std::string("no landmarks given") : landmarks.reason) + ")";
        searchArea = cv::Mat::zeros(image.size(), CV_8U);
    }
    if (!searchArea.empty())
        for (const auto& b : userBoxes) searchArea(b).setTo(255);
    if (!spreadArea.empty() && cv::countNonZero(spreadArea) < 16) spreadArea = searchArea;
    if (spreadArea.empty()) spreadArea = searchArea;
    reportProgress(progress, "detect: edge points", 0.1);

    if (!searchArea.empty() && cv::countNonZero(searchArea) == 0) {
        if (res.reason.empty()) res.reason = "empty search area (face area lies outside the image)";
        res.edges.edges = cv::Mat::zeros(image.size(), CV_8U);
        addUserRegions(std::vector<std::vector<const EdgeLine*>>(userBoxes.size()));
        return finish();
    }
    // Spread from the face only (not the user boxes), then the rule over the search area.
    EdgePointOptions eo = o.edges;
    if (eo.localWindow <= 0 && o.localWindowFace > 0 && haveFace) eo.localWindow = o.localWindowFace * fw;
    res.minLineContrastUsed = o.minLineContrast;
    res.clusterMaxAngleUsed = o.clusterMaxAngleDeg;
    if (eo.epsilon <= 0 && !spreadArea.empty() && !userBoxes.empty() && haveFace) {
        const EdgePointResult probe = detectEdgePoints(lum, eo, spreadArea);
        eo.epsilon = probe.epsilon;
        res.edges = detectEdgePoints(lum, eo, searchArea);
        res.edges.spread = probe.spread;
    } else {
        res.edges = detectEdgePoints(lum, eo, searchArea);
    }
    // With user boxes the epsilon comes from the face alone and is one number (no local map).
    res.localWindowUsed = res.edges.epsilonMap.empty() ? 0.0 : eo.localWindow;
    reportProgress(progress, "detect: lines", 0.5);

    // Lines, then removal of short ones, excluded pixels and facial features (clipped).
    std::vector<EdgeLine> lines = traceLines(res.edges.edges, res.edges.strength);
    res.chainGapUsed = o.chainGapFace > 0 ? o.chainGapFace * fw : 0.0;
    if (o.chainGapFace > 0)
        lines = chainCollinearLines(std::move(lines), std::max(3.0, o.chainMinShare * res.minLineLengthUsed), o.chainGapFace * fw,
                                    o.chainMaxAngleDeg, o.chainMaxOffset, res.edges.strength);
    cv::Mat userMask = cv::Mat::zeros(image.size(), CV_8U);
    for (const auto& b : userBoxes) userMask(b).setTo(255);
    const cv::Mat& labels = res.features.labels;
    for (auto& line : lines) {
        if (line.extent < res.minLineLengthUsed) {
            line.removedBy = "short";
            res.removedLines.push_back(std::move(line));
            continue;
        }
        EdgeLine keep;
        std::map<std::string, EdgeLine> removed;
        for (const auto& p : line.points) {
            std::string why;
            if (!o.excludeMask.empty() && o.excludeMask.at<uchar>(p)) why = "excluded";
            else if (!userMask.at<uchar>(p) && !labels.empty() && labels.at<uchar>(p))
                why = featureName(static_cast<FacialFeature>(labels.at<uchar>(p)));
            if (why.empty()) keep.points.push_back(p);
            else removed[why].points.push_back(p);
        }
        std::string dominant;
        size_t most = 0;
        for (auto& [why, part] : removed)
            if (part.points.size() > most) { most = part.points.size(); dominant = why; }
        // A clipped line may fall apart (e.g. a lip line leaving the mask on both sides): re-trace its pieces.
        std::vector<EdgeLine> pieces;
        if (removed.empty()) {
            pieces.push_back(std::move(keep));
        } else if (!keep.points.empty()) {
            const cv::Rect b = cv::boundingRect(keep.points);
            cv::Mat local = cv::Mat::zeros(b.size(), CV_8U);
            for (const auto& p : keep.points) local.at<uchar>(p - b.tl()) = 1;
            for (auto& piece : traceLines(local)) {
                for (auto& p : piece.points) p += b.tl();
                pieces.push_back(std::move(piece));
            }
        }
        bool anyKept = false, faintSeen = false;
        for (auto& piece : pieces) {
            updateLineStatistics(piece, res.edges.strength);
            piece.contrast = lineContrast(piece, res.edges);
            const bool faint = piece.contrast < o.minLineContrast && piece.elongation < o.faintElongation;
            if (faint) faintSeen = true;
            if (piece.extent >= res.minLineLengthUsed && !faint &&
                (o.maxPixelsPerLength <= 0 || piece.length() <= o.maxPixelsPerLength * piece.extent)) {
                res.keptLines.push_back(std::move(piece));
                anyKept = true;
            } else if (!removed.empty()) {
                for (const auto& p : piece.points) removed[dominant].points.push_back(p);
            }
        }
        if (!anyKept) {
            line.removedBy = dominant.empty() ? (line.length() > o.maxPixelsPerLength * line.extent && o.maxPixelsPerLength > 0 ? "blob" : "short") : dominant;
            if (dominant.empty() && faintSeen) line.removedBy = "faint";
            res.removedLines.push_back(std::move(line));
            continue;
        }
        for (auto& [why, part] : removed) {
            part.removedBy = why;
            updateLineStatistics(part, res.edges.strength);
            res.removedLines.push_back(std::move(part));
        }
    }
    // Lines that the face's own shading explains (DetectOptions::shading): the face's shape, not wrinkles;
    // and lines where the image runs no one way (minLineCoherence): texture chained into a clump.
    const bool byShading = !o.shading.empty() && o.maxShadingShare > 0, byCoherence = o.minLineCoherence > 0;
    if ((byShading || byCoherence) && !res.keptLines.empty()) {
        const std::vector<double> shares =
            byShading ? lineShadingShares(image, o.shading, res.keptLines, o.shadingSigmaPx) : std::vector<double>();
        const std::vector<double> coherences =
            byCoherence ? lineCoherences(lum, res.keptLines, o.coherenceGradientPx, o.coherenceIntegratePx) : std::vector<double>();
        std::vector<EdgeLine> kept;
        for (size_t i = 0; i < res.keptLines.size(); ++i) {
            EdgeLine& l = res.keptLines[i];
            int inUser = 0;
            for (const auto& p : l.points) inUser += userMask.at<uchar>(p) ? 1 : 0;
            const char* why = 2 * inUser > l.length()                                 ? nullptr
                              : byShading && shares[i] > o.maxShadingShare           ? "shading"
                              : byCoherence && coherences[i] < o.minLineCoherence && l.contrast < o.incoherentContrast &&
                                        l.elongation < o.faintElongation
                                  ? "incoherent"
                                                                                      : nullptr;
            if (why) {
                l.removedBy = why;
                res.removedLines.push_back(std::move(l));
            } else {
                kept.push_back(std::move(l));
            }
        }
        res.keptLines = std::move(kept);
    }
    reportProgress(progress, "detect: regions", 0.8);

    // Lines mostly inside a user box belong to it; the rest are clustered into line sets.
    std::vector<std::vector<const EdgeLine*>> perBox(userBoxes.size());
    std::vector<EdgeLine> autoLines;
    std::vector<size_t> autoIndex;
    for (size_t i = 0; i < res.keptLines.size(); ++i) {
        const EdgeLine& l = res.keptLines[i];
        int inUser = 0;
        for (const auto& p : l.points) inUser += userMask.at<uchar>(p) ? 1 : 0;
        if (2 * inUser > l.length()) {
            const cv::Point c = l.points[l.points.size() / 2];
            size_t best = 0;
            for (size_t b = 0; b < userBoxes.size(); ++b)
                if (userBoxes[b].contains(c)) { best = b; break; }
            perBox[best].push_back(&l);
        } else {
            autoLines.push_back(l);
            autoIndex.push_back(i);
        }
    }
    const std::vector<int> sets = clusterLines(autoLines, image.size(), res.clusterDistanceUsed, o.clusterMaxAngleDeg);
    const int numSets = sets.empty() ? 0 : *std::max_element(sets.begin(), sets.end()) + 1;
    std::vector<std::vector<const EdgeLine*>> members(static_cast<size_t>(numSets));
    for (size_t i = 0; i < autoLines.size(); ++i) members[static_cast<size_t>(sets[i])].push_back(&res.keptLines[autoIndex[i]]);
    std::vector<DetectedRegion> autoRegions;
    const int m = static_cast<int>(std::lround(res.regionMarginUsed));
    for (const auto& set : members) {
        if (set.empty()) continue;
        DetectedRegion r = regionOf(set);
        cv::Rect box = set.front()->box;
        for (const EdgeLine* l : set) box |= l->box;
        box.x -= m;
        box.y -= m;
        box.width += 2 * m;
        box.height += 2 * m;
        r.box = box & imageRect;
        r.source = "auto";
        autoRegions.push_back(r);
    }
    std::sort(autoRegions.begin(), autoRegions.end(), [](const DetectedRegion& a, const DetectedRegion& b) { return a.pixels > b.pixels; });
    res.regions = autoRegions;
    addUserRegions(perBox);

    // Wrinkle neighbourhood: kept lines dilated by the synthesis neighbourhood.
    cv::Mat lineMask = cv::Mat::zeros(image.size(), CV_8U);
    for (const auto& l : res.keptLines)
        for (const auto& p : l.points) lineMask.at<uchar>(p) = 255;
    if (o.neighbourhood > 0) {
        const int r = o.neighbourhood;
        cv::dilate(lineMask, lineMask, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * r + 1, 2 * r + 1)));
    }
    res.wrinkleMask |= lineMask;

    if (res.reason.empty() && autoRegions.empty()) {
        if (res.edges.count == 0) res.reason = "no edge points above epsilon " + std::to_string(res.edges.epsilon) + " (flat image?)";
        else res.reason = "no automatic regions: all " + std::to_string(lines.size()) + " lines were short or on facial features";
    }
    return finish();
}

DetectResult detectWrinkleRegions(const cv::Mat& image, LandmarkDetector& detector, const DetectOptions& options,
                                  const ProgressCallback& progress) {
    reportProgress(progress, "detect: landmarks", 0.0);
    const FaceLandmarks lm = detector.detect(image);
    return detectWrinkleRegions(image, lm, options, progress);
}

}  // namespace wrinkle
