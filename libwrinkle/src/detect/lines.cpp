// Paper 3.2: edge points -> lines (8-adjacency) -> line sets (spatial adjacency).
#include "wrinkle/detect/lines.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <opencv2/imgproc.hpp>

#include "wrinkle/error.hpp"

namespace wrinkle {

void updateLineStatistics(EdgeLine& line, const cv::Mat& strength) {
    line.box = line.points.empty() ? cv::Rect() : cv::boundingRect(line.points);
    const size_t n = line.points.size();
    line.meanStrength = 0;
    line.orientationDeg = 0;
    line.extent = 0;
    line.elongation = 1;
    if (n == 0) return;
    double sx = 0, sy = 0, ss = 0;
    for (const auto& p : line.points) {
        sx += p.x;
        sy += p.y;
        if (!strength.empty()) ss += strength.at<float>(p);
    }
    const double mx = sx / n, my = sy / n;
    line.meanStrength = strength.empty() ? 0.0 : ss / n;
    double cxx = 0, cyy = 0, cxy = 0;
    for (const auto& p : line.points) {
        const double dx = p.x - mx, dy = p.y - my;
        cxx += dx * dx;
        cyy += dy * dy;
        cxy += dx * dy;
    }
    // Principal axis of the 2x2 covariance.
    const double angle = 0.5 * std::atan2(2.0 * cxy, cxx - cyy);
    double deg = angle * 180.0 / M_PI;
    if (deg < 0) deg += 180.0;
    if (deg >= 180.0) deg -= 180.0;
    line.orientationDeg = deg;
    const double ux = std::cos(angle), uy = std::sin(angle);
    double lo = 1e300, hi = -1e300;
    for (const auto& p : line.points) {
        const double t = (p.x - mx) * ux + (p.y - my) * uy;
        lo = std::min(lo, t);
        hi = std::max(hi, t);
    }
    line.extent = hi - lo + 1.0;
    const double tr = cxx + cyy, det = cxx * cyy - cxy * cxy;
    const double l1 = 0.5 * tr + std::sqrt(std::max(0.0, 0.25 * tr * tr - det)), l2 = tr - l1;
    // A one-pixel-wide straight run has l2 = 0: count each pixel as 1/12 px^2 across (a unit square's variance).
    line.elongation = l1 > 0 ? std::sqrt(l1 / std::max(l2, n / 12.0)) : 1.0;
}

std::vector<EdgeLine> traceLines(const cv::Mat& edges, const cv::Mat& strength) {
    if (edges.empty()) return {};
    if (edges.type() != CV_8UC1) throw InvalidInputError("traceLines: edges must be CV_8UC1");
    if (!strength.empty() && (strength.type() != CV_32FC1 || strength.size() != edges.size()))
        throw InvalidInputError("traceLines: strength must be CV_32FC1 of the edges' size");
    cv::Mat bin = edges != 0;
    cv::Mat labels;
    const int n = cv::connectedComponents(bin, labels, 8, CV_32S);
    std::vector<EdgeLine> lines(static_cast<size_t>(std::max(0, n - 1)));
    for (int y = 0; y < labels.rows; ++y) {
        const int* l = labels.ptr<int>(y);
        for (int x = 0; x < labels.cols; ++x)
            if (l[x] > 0) lines[static_cast<size_t>(l[x] - 1)].points.emplace_back(x, y);
    }
    for (auto& line : lines) updateLineStatistics(line, strength);
    return lines;
}

double axialAngleDifference(double aDeg, double bDeg) {
    double d = std::fmod(std::fabs(aDeg - bDeg), 180.0);
    return std::min(d, 180.0 - d);
}

std::vector<int> clusterLines(const std::vector<EdgeLine>& lines, cv::Size imageSize, double distance, double maxAngleDeg) {
    std::vector<int> ids(lines.size(), -1);
    if (lines.empty()) return ids;
    if (imageSize.width <= 0 || imageSize.height <= 0) throw InvalidInputError("clusterLines: empty image size");
    if (!std::isfinite(distance) || !std::isfinite(maxAngleDeg)) throw InvalidInputError("clusterLines: distance and angle must be finite");
    // Union-find over lines; a pair joins when some pixel of one lies within `distance`
    // of a pixel of the other (Euclidean, via a distance transform around the first)
    // and their directions differ by at most maxAngleDeg.
    std::vector<size_t> parent(lines.size());
    for (size_t i = 0; i < parent.size(); ++i) parent[i] = i;
    auto root = [&](size_t i) {
        while (parent[i] != i) i = parent[i] = parent[parent[i]];
        return i;
    };
    const int R = static_cast<int>(std::ceil(std::max(0.0, distance)));
    for (size_t i = 0; i < lines.size(); ++i) {
        if (lines[i].points.empty()) continue;
        const cv::Rect bi = cv::boundingRect(lines[i].points);
        const cv::Rect grown(bi.x - R, bi.y - R, bi.width + 2 * R, bi.height + 2 * R);
        cv::Mat dist;
        for (size_t j = i + 1; j < lines.size(); ++j) {
            if (lines[j].points.empty() || root(i) == root(j)) continue;
            if (axialAngleDifference(lines[i].orientationDeg, lines[j].orientationDeg) > maxAngleDeg) continue;
            if ((cv::boundingRect(lines[j].points) & grown).empty()) continue;
            if (dist.empty()) {
                cv::Mat notLine(grown.size(), CV_8U, cv::Scalar(255));
                for (const auto& p : lines[i].points) notLine.at<uchar>(p - grown.tl()) = 0;
                cv::distanceTransform(notLine, dist, cv::DIST_L2, cv::DIST_MASK_PRECISE);
            }
            for (const auto& p : lines[j].points)
                if (grown.contains(p) && dist.at<float>(p - grown.tl()) <= distance) {
                    parent[root(j)] = root(i);
                    break;
                }
        }
    }
    std::map<size_t, int> renumber;
    for (size_t i = 0; i < lines.size(); ++i) {
        auto it = renumber.find(root(i));
        if (it == renumber.end()) it = renumber.emplace(root(i), static_cast<int>(renumber.size())).first;
        ids[i] = it->second;
    }
    return ids;
}

}  // namespace wrinkle
