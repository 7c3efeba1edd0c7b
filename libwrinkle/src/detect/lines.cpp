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

namespace {

struct Axis {
    cv::Point2d c, u, e0, e1;  // centroid, unit direction, end points along it
};

Axis axisOf(const EdgeLine& l) {
    Axis a;
    for (const auto& p : l.points) a.c += cv::Point2d(p.x, p.y);
    a.c *= 1.0 / static_cast<double>(l.points.size());
    const double t = l.orientationDeg * M_PI / 180.0;
    a.u = cv::Point2d(std::cos(t), std::sin(t));
    double lo = 1e300, hi = -1e300;
    for (const auto& p : l.points) {
        const double s = (p.x - a.c.x) * a.u.x + (p.y - a.c.y) * a.u.y;
        lo = std::min(lo, s);
        hi = std::max(hi, s);
    }
    a.e0 = a.c + a.u * lo;
    a.e1 = a.c + a.u * hi;
    return a;
}

double offsetFromAxis(const Axis& a, const cv::Point2d& p) {
    const cv::Point2d d = p - a.c;
    return std::fabs(d.x * a.u.y - d.y * a.u.x);
}

}  // namespace

std::vector<EdgeLine> chainCollinearLines(std::vector<EdgeLine> lines, double minExtent, double maxGap, double maxAngleDeg,
                                          double maxOffset, const cv::Mat& strength) {
    if (!(maxGap > 0) || !(maxAngleDeg >= 0) || !(maxOffset >= 0)) return lines;
    std::vector<size_t> cand;
    for (size_t i = 0; i < lines.size(); ++i)
        if (!lines[i].points.empty() && lines[i].extent >= minExtent && lines[i].elongation >= 2.0) cand.push_back(i);
    std::vector<Axis> axes;
    axes.reserve(cand.size());
    for (size_t i : cand) axes.push_back(axisOf(lines[i]));
    std::vector<size_t> parent(cand.size());
    for (size_t i = 0; i < parent.size(); ++i) parent[i] = i;
    auto root = [&](size_t i) {
        while (parent[i] != i) i = parent[i] = parent[parent[i]];
        return i;
    };
    for (size_t a = 0; a < cand.size(); ++a)
        for (size_t b = a + 1; b < cand.size(); ++b) {
            const EdgeLine &la = lines[cand[a]], &lb = lines[cand[b]];
            // Cheap reject: boxes farther apart than the gap.
            const cv::Rect ga(la.box.x - static_cast<int>(maxGap) - 1, la.box.y - static_cast<int>(maxGap) - 1,
                              la.box.width + 2 * static_cast<int>(maxGap) + 2, la.box.height + 2 * static_cast<int>(maxGap) + 2);
            if ((ga & lb.box).empty()) continue;
            if (axialAngleDifference(la.orientationDeg, lb.orientationDeg) > maxAngleDeg) continue;
            const Axis &A = axes[a], &B = axes[b];
            double gap = 1e300;
            cv::Point2d pa, pb;
            for (const auto& x : {A.e0, A.e1})
                for (const auto& y : {B.e0, B.e1})
                    if (cv::norm(x - y) < gap) {
                        gap = cv::norm(x - y);
                        pa = x;
                        pb = y;
                    }
            if (gap > maxGap) continue;
            // End to end, not side by side: the facing end points lie near each other's axis,
            // and the two pieces do not overlap much along the direction.
            if (offsetFromAxis(A, pb) > maxOffset || offsetFromAxis(B, pa) > maxOffset) continue;
            const double sb = (B.c - A.c).dot(A.u);
            const double halfA = 0.5 * cv::norm(A.e1 - A.e0), halfB = 0.5 * cv::norm(B.e1 - B.e0);
            if (std::fabs(sb) < 0.5 * (halfA + halfB)) continue;
            parent[root(b)] = root(a);
        }
    std::map<size_t, size_t> target;  // chain root -> index of its first line
    std::vector<bool> drop(lines.size(), false), joined(lines.size(), false);
    for (size_t k = 0; k < cand.size(); ++k) {
        const size_t r = root(k);
        auto it = target.find(r);
        if (it == target.end()) {
            target.emplace(r, cand[k]);
            continue;
        }
        auto& into = lines[it->second].points;
        into.insert(into.end(), lines[cand[k]].points.begin(), lines[cand[k]].points.end());
        drop[cand[k]] = true;
        joined[it->second] = true;
    }
    std::vector<EdgeLine> out;
    out.reserve(lines.size());
    for (size_t i = 0; i < lines.size(); ++i) {
        if (drop[i]) continue;
        if (joined[i]) updateLineStatistics(lines[i], strength);
        out.push_back(std::move(lines[i]));
    }
    return out;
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

std::vector<double> lineCoherences(const cv::Mat& luminance, const std::vector<EdgeLine>& lines, double gradientPx,
                                   double integratePx) {
    if (luminance.empty() || luminance.type() != CV_32F) throw InvalidInputError("lineCoherences: need a non-empty CV_32F image");
    if (!(integratePx > 0)) throw InvalidInputError("lineCoherences: the integration sigma must be > 0");
    std::vector<double> out(lines.size(), 0.0);
    // over the lines' box grown by the filters' reach (OpenCV's kernels: 4 sigma, Sobel 1 px): as over the whole image
    cv::Rect box;
    for (const auto& l : lines)
        for (const cv::Point& p : l.points) box |= cv::Rect(p.x, p.y, 1, 1);
    if (box.empty()) return out;
    const int grow = int(std::ceil(4.0 * std::max(gradientPx, 0.0) + 4.0 * integratePx)) + 3;
    box = cv::Rect(box.x - grow, box.y - grow, box.width + 2 * grow, box.height + 2 * grow) &
          cv::Rect(0, 0, luminance.cols, luminance.rows);
    cv::Mat f, gx, gy;
    if (gradientPx >= 0.3) cv::GaussianBlur(luminance(box), f, cv::Size(), gradientPx, gradientPx, cv::BORDER_REPLICATE);
    else f = luminance(box).clone();
    cv::Sobel(f, gx, CV_32F, 1, 0, 3, 1.0 / 8.0, 0.0, cv::BORDER_REPLICATE);
    cv::Sobel(f, gy, CV_32F, 0, 1, 3, 1.0 / 8.0, 0.0, cv::BORDER_REPLICATE);
    cv::Mat jxx = gx.mul(gx), jxy = gx.mul(gy), jyy = gy.mul(gy);
    for (cv::Mat* j : {&jxx, &jxy, &jyy}) cv::GaussianBlur(*j, *j, cv::Size(), integratePx, integratePx, cv::BORDER_REPLICATE);
    for (size_t i = 0; i < lines.size(); ++i) {
        double sum = 0;
        int n = 0;
        for (const cv::Point& q : lines[i].points) {
            if (!box.contains(q)) continue;
            const cv::Point p = q - box.tl();
            const double a = jxx.at<float>(p), b = jxy.at<float>(p), d = jyy.at<float>(p), tr = a + d;
            const double c = tr > 1e-20 ? std::sqrt((a - d) * (a - d) + 4 * b * b) / tr : 0.0;
            sum += std::min(1.0, c * c);
            ++n;
        }
        out[i] = n > 0 ? sum / n : 0.0;
    }
    return out;
}

}  // namespace wrinkle
