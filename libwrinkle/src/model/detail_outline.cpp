// The face's outline in a photo matched to the model's occluding contour.
#include "model/detail_outline.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <utility>

#include "wrinkle/error.hpp"

namespace wrinkle::detail {

void vertexRings(const Eigen::MatrixX3i& triangles, int nv, std::vector<std::vector<int>>& neighbours,
                 std::vector<bool>& border) {
    neighbours.assign(size_t(nv), {});
    border.assign(size_t(nv), false);
    std::vector<std::pair<int, int>> edges;
    edges.reserve(size_t(triangles.rows()) * 3);
    for (Eigen::Index f = 0; f < triangles.rows(); ++f)
        for (int e = 0; e < 3; ++e) {
            const int a = triangles(f, e), b = triangles(f, (e + 1) % 3);
            edges.emplace_back(std::min(a, b), std::max(a, b));
        }
    std::sort(edges.begin(), edges.end());
    for (size_t i = 0; i < edges.size();) {
        size_t j = i;
        while (j < edges.size() && edges[j] == edges[i]) ++j;
        const auto [a, b] = edges[i];
        neighbours[size_t(a)].push_back(b);
        neighbours[size_t(b)].push_back(a);
        if (j - i == 1) border[size_t(a)] = border[size_t(b)] = true;
        i = j;
    }
}

namespace {

float bilinear(const cv::Mat& m, double x, double y) {
    const int x0 = int(std::floor(x)), y0 = int(std::floor(y));
    if (x0 < 0 || y0 < 0 || x0 + 1 >= m.cols || y0 + 1 >= m.rows) return 0.f;
    const float ax = float(x - x0), ay = float(y - y0);
    const float* r0 = m.ptr<float>(y0);
    const float* r1 = m.ptr<float>(y0 + 1);
    return (1 - ay) * ((1 - ax) * r0[x0] + ax * r0[x0 + 1]) + ay * ((1 - ax) * r1[x0] + ax * r1[x0 + 1]);
}

}  // namespace

OutlineEdges::OutlineEdges(const cv::Mat& image, const FaceMesh& mesh, std::vector<bool> region, double smoothPx,
                           const cv::Rect& faceBox, double threshold, bool colour)
    : triangles_(mesh.triangles) {
    if (image.empty() || (image.type() != CV_8UC3 && image.type() != CV_8UC1))
        throw InvalidInputError("face fit outline: the photo must be 8-bit BGR or grey");
    if (!region.empty() && region.size() != size_t(mesh.numVertices()))
        throw InvalidInputError("face fit outline: the region must have one flag per vertex");
    // the face and a margin of its width around it (a large photo's rest is never searched)
    const cv::Rect full(0, 0, image.cols, image.rows);
    const int margin = int(std::ceil(0.75 * std::max(faceBox.width, faceBox.height)));
    cv::Rect roi = cv::Rect(faceBox.x - margin, faceBox.y - margin, faceBox.width + 2 * margin, faceBox.height + 2 * margin) & full;
    if (roi.area() == 0) roi = full;
    origin_ = Eigen::Vector2d(roi.x, roi.y);
    std::vector<cv::Mat> channels;
    if (image.channels() == 3 && colour) {
        cv::split(image(roi), channels);
    } else {
        channels.emplace_back();
        if (image.channels() == 3) cv::cvtColor(image(roi), channels[0], cv::COLOR_BGR2GRAY);
        else channels[0] = image(roi).clone();
    }
    for (cv::Mat& c : channels) {
        c.convertTo(c, CV_32F, 1.0 / 255.0);
        if (smoothPx > 0) cv::GaussianBlur(c, c, cv::Size(), smoothPx);
        gx_.emplace_back();
        gy_.emplace_back();
        cv::Sobel(c, gx_.back(), CV_32F, 1, 0, 3, 0.125);
        cv::Sobel(c, gy_.back(), CV_32F, 0, 1, 3, 0.125);
    }
    std::vector<bool> border;
    vertexRings(mesh.triangles, mesh.numVertices(), neighbours_, border);
    usable_.assign(size_t(mesh.numVertices()), false);
    for (int v = 0; v < mesh.numVertices(); ++v) usable_[size_t(v)] = !border[size_t(v)] && (region.empty() || region[size_t(v)]);
    // the face's own edge strength: 90th percentile of the gradient magnitude in its box
    const cv::Rect box = (faceBox & roi) - roi.tl();
    std::vector<float> mags;
    for (int y = box.y; y < box.y + box.height; ++y)
        for (int x = box.x; x < box.x + box.width; ++x) {
            float m2 = 0;
            for (size_t c = 0; c < gx_.size(); ++c) m2 += gx_[c].at<float>(y, x) * gx_[c].at<float>(y, x) + gy_[c].at<float>(y, x) * gy_[c].at<float>(y, x);
            mags.push_back(std::sqrt(m2));
        }
    if (!mags.empty()) {
        auto nth = mags.begin() + std::ptrdiff_t(0.9 * double(mags.size() - 1));
        std::nth_element(mags.begin(), nth, mags.end());
        minEdge_ = threshold * double(*nth);
    }
    minEdge_ = std::max(minEdge_, 1e-3);
}

double OutlineEdges::strength(const Eigen::Vector2d& x, const Eigen::Vector2d& n) const {
    if (gx_.size() == 1) return std::abs(bilinear(gx_[0], x.x(), x.y()) * n.x() + bilinear(gy_[0], x.x(), x.y()) * n.y());
    double s2 = 0;
    for (size_t c = 0; c < gx_.size(); ++c) {
        const double d = bilinear(gx_[c], x.x(), x.y()) * n.x() + bilinear(gy_[c], x.x(), x.y()) * n.y();
        s2 += d * d;
    }
    return std::sqrt(s2);
}

std::vector<OutlineMatch> OutlineEdges::match(const Eigen::MatrixX3d& V, const Intrinsics& k, double searchPx) const {
    const int nv = int(V.rows());
    const Eigen::MatrixX3d N = computeVertexNormals(V, triangles_);
    std::vector<signed char> facing(static_cast<size_t>(nv));
    std::vector<Eigen::Vector2d> px(static_cast<size_t>(nv));
    for (int v = 0; v < nv; ++v) {
        facing[size_t(v)] = N.row(v).dot(V.row(v)) < 0 ? 1 : 0;
        const double z = std::max(V(v, 2), 1e-4);
        px[size_t(v)] = Eigen::Vector2d(k.fx * V(v, 0) / z + k.cx, k.fy * V(v, 1) / z + k.cy) - origin_;  // the crop's pixels
    }
    // the projected mesh's footprint, holes (eyes, mouth) filled: what lies outside is background
    const int W = gx_[0].cols, H = gx_[0].rows;
    cv::Mat mask = cv::Mat::zeros(H, W, CV_8U);
    for (Eigen::Index f = 0; f < triangles_.rows(); ++f) {
        cv::Point tri[3];
        bool front = true;
        for (int c = 0; c < 3; ++c) {
            const int v = triangles_(f, c);
            if (!(V(v, 2) > 0)) front = false;
            tri[c] = cv::Point(int(std::lround(px[size_t(v)].x() * 4)), int(std::lround(px[size_t(v)].y() * 4)));
        }
        if (front) cv::fillConvexPoly(mask, tri, 3, cv::Scalar(255), cv::LINE_8, 2);
    }
    std::vector<std::vector<cv::Point>> outer;
    cv::findContours(mask, outer, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
    mask.setTo(0);
    cv::drawContours(mask, outer, -1, cv::Scalar(255), cv::FILLED);
    auto inside = [&](const Eigen::Vector2d& p) {
        const int x = int(std::lround(p.x())), y = int(std::lround(p.y()));
        return x >= 0 && y >= 0 && x < W && y < H && mask.at<uchar>(y, x) != 0;
    };
    std::vector<OutlineMatch> out;
    const int steps = std::max(1, int(std::ceil(searchPx)));
    std::vector<double> e(size_t(2 * steps + 1));
    for (int v = 0; v < nv; ++v) {
        if (!usable_[size_t(v)] || !facing[size_t(v)]) continue;
        bool contour = false;
        for (int u : neighbours_[size_t(v)]) contour = contour || !facing[size_t(u)];
        if (!contour) continue;
        // the contour's outward normal in the image: where the vertex normal moves its projection
        const Eigen::Vector3d p = V.row(v).transpose(), q = p + 1e-3 * N.row(v).transpose().normalized();
        if (!(q.z() > 0)) continue;
        Eigen::Vector2d n = Eigen::Vector2d(k.fx * q.x() / q.z() + k.cx, k.fy * q.y() / q.z() + k.cy) - origin_ - px[size_t(v)];
        if (!(n.norm() > 1e-9)) continue;
        n.normalize();
        const Eigen::Vector2d& x0 = px[size_t(v)];
        if (inside(x0 + 3.0 * n)) continue;  // an inner contour (nose, ear): the mesh lies beyond it
        for (int s = -steps; s <= steps; ++s) {
            const Eigen::Vector2d x = x0 + double(s) * n;
            e[size_t(s + steps)] = strength(x, n);
        }
        int best = -1;
        for (int i = 1; i + 1 < int(e.size()); ++i)
            if (e[size_t(i)] >= minEdge_ && e[size_t(i)] >= e[size_t(i - 1)] && e[size_t(i)] >= e[size_t(i + 1)] &&
                (best < 0 || e[size_t(i)] > e[size_t(best)]))
                best = i;
        if (best < 0) continue;
        // sub-pixel: the parabola through the maximum and its neighbours
        const double a = e[size_t(best - 1)], b = e[size_t(best)], c = e[size_t(best + 1)];
        const double den = a - 2 * b + c;
        const double off = std::abs(den) > 1e-12 ? std::clamp(0.5 * (a - c) / den, -0.5, 0.5) : 0.0;
        out.push_back({v, origin_ + x0 + (double(best - steps) + off) * n, n});
    }
    return out;
}

/// Which vertices may match the photo's outline: all of them, or the face's (between the chin
/// and above the brows, in front of the ears: hair, ears and collars hide the rest in a photo).
std::vector<bool> outlineRegion(const FaceModel& m, OutlineRegion region) {
    const int nv = m.numVertices();
    if (region == OutlineRegion::Head) return std::vector<bool>(size_t(nv), true);
    const Eigen::MatrixX3d& V = m.rig.neutral.vertices;
    const std::vector<int>& lm = m.rig.landmarkVertices;
    const double mm = millimetresPerUnit(m.rig.neutral.units);
    double browY = -1e300;
    for (int i = 17; i < 27; ++i) browY = std::max(browY, V(lm[size_t(i)], 1));
    const double chinY = V(lm[8], 1);
    const double earZ = 0.5 * (V(lm[0], 2) + V(lm[16], 2));
    std::vector<bool> in(size_t(nv), false);
    for (int v = 0; v < nv; ++v) {
        const bool below = V(v, 1) <= chinY - 10.0 / mm;
        in[size_t(v)] = region == OutlineRegion::FaceAndNeck ? V(v, 1) < browY + 25.0 / mm && (below || V(v, 2) > earZ)
                                                            : !below && V(v, 1) < browY + 25.0 / mm && V(v, 2) > earZ;
    }
    return in;
}


}  // namespace wrinkle::detail
