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

std::vector<int> clusterLines(const std::vector<EdgeLine>& lines, cv::Size imageSize, double distance) {
    std::vector<int> ids(lines.size(), -1);
    if (lines.empty()) return ids;
    if (imageSize.width <= 0 || imageSize.height <= 0) throw InvalidInputError("clusterLines: empty image size");
    cv::Mat mask = cv::Mat::zeros(imageSize, CV_8U);
    for (const auto& line : lines)
        for (const auto& p : line.points)
            if (p.x >= 0 && p.y >= 0 && p.x < imageSize.width && p.y < imageSize.height) mask.at<uchar>(p) = 255;
    // Disks of radius r around both lines touch (8-adjacency) when the lines are about 2r + 1 apart.
    const int r = static_cast<int>(std::ceil(std::max(0.0, distance - 1.0) / 2.0));
    if (r > 0) {
        const cv::Mat k = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * r + 1, 2 * r + 1));
        cv::dilate(mask, mask, k);
    }
    cv::Mat labels;
    cv::connectedComponents(mask, labels, 8, CV_32S);
    std::map<int, int> renumber;
    for (size_t i = 0; i < lines.size(); ++i) {
        if (lines[i].points.empty()) continue;
        const cv::Point p = lines[i].points.front();
        if (p.x < 0 || p.y < 0 || p.x >= imageSize.width || p.y >= imageSize.height) continue;
        const int l = labels.at<int>(p);
        auto it = renumber.find(l);
        if (it == renumber.end()) it = renumber.emplace(l, static_cast<int>(renumber.size())).first;
        ids[i] = it->second;
    }
    // Lines entirely outside the image get their own sets.
    int next = static_cast<int>(renumber.size());
    for (int& id : ids)
        if (id < 0) id = next++;
    return ids;
}

}  // namespace wrinkle
