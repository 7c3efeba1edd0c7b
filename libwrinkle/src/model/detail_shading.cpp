// The photo's shading for the face fit.
#include "model/detail_shading.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "wrinkle/error.hpp"

namespace wrinkle::detail {

ShadingImage::ShadingImage(const cv::Mat& image, double smoothPx, const cv::Rect& roi, int channel) {
    if (image.empty() || (image.type() != CV_8UC3 && image.type() != CV_8UC1))
        throw InvalidInputError("face fit shading: the photo must be 8-bit BGR or grey");
    if (channel < -1 || channel > 2)
        throw InvalidInputError("face fit shading: channel must be -1 (grey) or 0..2 (BGR)");
    cv::Rect r = roi & cv::Rect(0, 0, image.cols, image.rows);
    if (r.area() == 0) r = cv::Rect(0, 0, image.cols, image.rows);
    origin_ = r.tl();
    if (image.channels() == 1)
        grey_ = image(r).clone();
    else if (channel >= 0)
        cv::extractChannel(image(r), grey_, channel);
    else
        cv::cvtColor(image(r), grey_, cv::COLOR_BGR2GRAY);
    grey_.convertTo(grey_, CV_32F, 1.0 / 255.0);
    if (smoothPx > 0) cv::GaussianBlur(grey_, grey_, cv::Size(), smoothPx);
    cv::Sobel(grey_, gx_, CV_32F, 1, 0, 3, 0.125);
    cv::Sobel(grey_, gy_, CV_32F, 0, 1, 3, 0.125);
}

bool ShadingImage::sample(double x, double y, double& value, Eigen::Vector2d& gradient) const {
    x -= origin_.x;
    y -= origin_.y;
    const int x0 = int(std::floor(x)), y0 = int(std::floor(y));
    if (x0 < 0 || y0 < 0 || x0 + 1 >= grey_.cols || y0 + 1 >= grey_.rows) return false;
    const double ax = x - x0, ay = y - y0;
    auto at = [&](const cv::Mat& m) {
        const float* r0 = m.ptr<float>(y0);
        const float* r1 = m.ptr<float>(y0 + 1);
        return (1 - ay) * ((1 - ax) * r0[x0] + ax * r0[x0 + 1]) + ay * ((1 - ax) * r1[x0] + ax * r1[x0 + 1]);
    };
    value = at(grey_);
    gradient = Eigen::Vector2d(at(gx_), at(gy_));
    return true;
}

cv::Mat skinMask(const std::vector<cv::Point2f>& p, cv::Size size, double neck) {
    cv::Mat mask = cv::Mat::zeros(size, CV_8U);
    if (p.size() != 68) return mask;
    const double width = cv::boundingRect(p).width;
    // the jaw line and the brows raised by a fifth of the face's width (the forehead)
    std::vector<cv::Point> outline;
    for (int i = 0; i <= 16; ++i) outline.emplace_back(p[size_t(i)]);
    const cv::Point2f up(0.f, -float(0.2 * width));
    for (int i = 26; i >= 17; --i) outline.emplace_back(p[size_t(i)] + up);
    cv::fillPoly(mask, std::vector<std::vector<cv::Point>>{outline}, cv::Scalar(255));
    if (neck > 0) {
        std::vector<cv::Point> below;
        for (int i = 4; i <= 12; ++i) below.emplace_back(p[size_t(i)]);
        const cv::Point2f down(0.f, float(neck * width));
        for (int i = 12; i >= 4; --i) below.emplace_back(p[size_t(i)] + down);
        cv::fillPoly(mask, std::vector<std::vector<cv::Point>>{below}, cv::Scalar(255));
    }
    auto cut = [&](int from, int to, bool closed, double thickness) {
        std::vector<cv::Point> part;
        for (int i = from; i <= to; ++i) part.emplace_back(p[size_t(i)]);
        if (closed) cv::fillPoly(mask, std::vector<std::vector<cv::Point>>{part}, cv::Scalar(0));
        cv::polylines(mask, part, closed, cv::Scalar(0), std::max(1, int(std::lround(thickness * width))));
    };
    cut(36, 41, true, 0.08);  // eyes
    cut(42, 47, true, 0.08);
    cut(17, 21, false, 0.08);  // brows
    cut(22, 26, false, 0.08);
    cut(31, 35, false, 0.06);  // nostrils
    cut(48, 59, true, 0.06);  // lips
    return mask;
}

std::vector<bool> visibleVertices(const Eigen::MatrixX3d& V, const Eigen::MatrixX3i& T, const Intrinsics& k, double scale,
                                  double tol) {
    const int W = std::max(1, int(std::ceil(k.width * scale))), H = std::max(1, int(std::ceil(k.height * scale)));
    const int nv = int(V.rows());
    std::vector<Eigen::Vector3d> s(static_cast<size_t>(nv));  // pixel x, y (scaled) and z
    for (int v = 0; v < nv; ++v) {
        const double z = V(v, 2);
        s[size_t(v)] = z > 1e-4 ? Eigen::Vector3d((k.fx * V(v, 0) / z + k.cx) * scale, (k.fy * V(v, 1) / z + k.cy) * scale, z)
                                : Eigen::Vector3d(-1e9, -1e9, -1);
    }
    std::vector<float> zbuf(size_t(W) * size_t(H), std::numeric_limits<float>::infinity());
    for (Eigen::Index f = 0; f < T.rows(); ++f) {
        const Eigen::Vector3d &a = s[size_t(T(f, 0))], &b = s[size_t(T(f, 1))], &c = s[size_t(T(f, 2))];
        if (a.z() <= 0 || b.z() <= 0 || c.z() <= 0) continue;
        const int x0 = std::max(0, int(std::floor(std::min({a.x(), b.x(), c.x()})))),
                  x1 = std::min(W - 1, int(std::ceil(std::max({a.x(), b.x(), c.x()}))));
        const int y0 = std::max(0, int(std::floor(std::min({a.y(), b.y(), c.y()})))),
                  y1 = std::min(H - 1, int(std::ceil(std::max({a.y(), b.y(), c.y()}))));
        const double den = (b.y() - c.y()) * (a.x() - c.x()) + (c.x() - b.x()) * (a.y() - c.y());
        if (std::abs(den) < 1e-12) continue;
        for (int y = y0; y <= y1; ++y)
            for (int x = x0; x <= x1; ++x) {
                const double l0 = ((b.y() - c.y()) * (x - c.x()) + (c.x() - b.x()) * (y - c.y())) / den;
                const double l1 = ((c.y() - a.y()) * (x - c.x()) + (a.x() - c.x()) * (y - c.y())) / den;
                const double l2 = 1 - l0 - l1;
                if (l0 < 0 || l1 < 0 || l2 < 0) continue;
                const float z = float(l0 * a.z() + l1 * b.z() + l2 * c.z());
                float& d = zbuf[size_t(y) * size_t(W) + size_t(x)];
                d = std::min(d, z);
            }
    }
    std::vector<bool> visible(static_cast<size_t>(nv), false);
    for (int v = 0; v < nv; ++v) {
        const Eigen::Vector3d& q = s[size_t(v)];
        if (q.z() <= 0) continue;
        // the nearest surface around the vertex's pixel (a vertex lies on its triangles' edges)
        float nearest = std::numeric_limits<float>::infinity();
        const int cx = int(std::lround(q.x())), cy = int(std::lround(q.y()));
        for (int y = cy - 1; y <= cy + 1; ++y)
            for (int x = cx - 1; x <= cx + 1; ++x)
                if (x >= 0 && y >= 0 && x < W && y < H) nearest = std::min(nearest, zbuf[size_t(y) * size_t(W) + size_t(x)]);
        visible[size_t(v)] = std::isfinite(nearest) && q.z() <= double(nearest) + tol;
    }
    return visible;
}

Eigen::Matrix<double, 9, 1> shBasis(const Eigen::Vector3d& n, Eigen::Matrix<double, 9, 3>* d) {
    const double x = n.x(), y = n.y(), z = n.z();
    Eigen::Matrix<double, 9, 1> Y;
    Y << 1, x, y, z, x * y, x * z, y * z, x * x - y * y, 3 * z * z - 1;
    if (d) {
        *d << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, y, x, 0, z, 0, x, 0, z, y, 2 * x, -2 * y, 0, 0, 0, 6 * z;
    }
    return Y;
}

Eigen::Matrix<double, 9, 1> fitLight(const std::vector<double>& I, const std::vector<Eigen::Vector3d>& N, double& scale) {
    Eigen::Matrix<double, 9, 1> l = Eigen::Matrix<double, 9, 1>::Zero();
    scale = 1;
    if (I.size() != N.size() || I.size() < 9) return l;
    std::vector<double> w(I.size(), 1.0), r(I.size());
    for (int round = 0; round < 8; ++round) {
        Eigen::Matrix<double, 9, 9> A = Eigen::Matrix<double, 9, 9>::Identity() * 1e-6;
        Eigen::Matrix<double, 9, 1> b = Eigen::Matrix<double, 9, 1>::Zero();
        for (size_t i = 0; i < I.size(); ++i) {
            const auto Y = shBasis(N[i]);
            A += w[i] * Y * Y.transpose();
            b += w[i] * I[i] * Y;
        }
        l = A.ldlt().solve(b);
        std::vector<double> a(I.size());
        for (size_t i = 0; i < I.size(); ++i) {
            r[i] = I[i] - l.dot(shBasis(N[i]));
            a[i] = std::abs(r[i]);
        }
        std::nth_element(a.begin(), a.begin() + std::ptrdiff_t(a.size() / 2), a.end());
        scale = std::max(1e-3, 1.4826 * a[a.size() / 2]);
        for (size_t i = 0; i < I.size(); ++i) w[i] = std::abs(r[i]) > 1.5 * scale ? 1.5 * scale / std::abs(r[i]) : 1.0;
    }
    return l;
}

}  // namespace wrinkle::detail
