// Scan fusion: register turned-head scans onto the frontal one, merge robustly.
#include "wrinkle/blendshape/scan_fusion.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

#include "wrinkle/capture/depth_points.hpp"
#include "wrinkle/capture/temporal_filter.hpp"
#include "wrinkle/error.hpp"

namespace wrinkle {

std::string ScanFusionResult::report() const {
    std::ostringstream s;
    s << "fusion: " << framesUsed << " scans used, " << skipped.size() << " skipped, " << scan.validPixels
      << " pixels, icp rmse " << meanIcpRmse * 1000 << " mm (" << icpIterations << " iterations, "
      << registrationSeconds << " s), merge " << fusionSeconds << " s";
    return s.str();
}

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

std::string sizeText(const cv::Mat& m) { return std::to_string(m.cols) + "x" + std::to_string(m.rows); }

// Why a frame cannot be used, or "" when it can.
std::string screen(const Frame& f) {
    if (f.status != FrameStatus::kOk)
        return std::string(toString(f.status)) + (f.message.empty() ? "" : " (" + f.message + ")");
    if (f.depth.empty()) return "no depth image";
    if (f.depth.type() != CV_32FC1) return "depth is not CV_32F metres";
    if (f.depth.cols != f.intrinsics.width || f.depth.rows != f.intrinsics.height)
        return "depth " + sizeText(f.depth) + " differs from its intrinsics " + std::to_string(f.intrinsics.width) + "x" +
               std::to_string(f.intrinsics.height);
    if (!f.rgb.empty() && f.rgb.size() != f.depth.size())
        return "rgb " + sizeText(f.rgb) + " does not match depth " + sizeText(f.depth);
    if (cv::countNonZero(f.depth > 0) == 0) return "all-zero depth";
    return {};
}

struct Sample {
    int pixel;
    float x, y, z;
};

FusedScan merge(const std::vector<cv::Mat>& depth, const std::vector<bool>& used, const std::vector<Pose>& poses,
                const Intrinsics& K, const ScanFusionOptions& o) {
    std::vector<Sample> samples;
    for (size_t i = 0; i < depth.size(); ++i) {
        if (!used[i]) continue;
        const PointCloud c = depthToPoints(depth[i], K);
        const Eigen::Matrix3d R = poses[i].linear();
        const Eigen::Vector3d t = poses[i].translation();
        for (int p = 0; p < c.size(); ++p) {
            const Eigen::Vector3d q = R * c.points.row(p).transpose() + t;
            if (!(q.z() > 0)) continue;
            const Eigen::Vector2d px = K.project(q);
            const int u = static_cast<int>(std::lround(px.x())), v = static_cast<int>(std::lround(px.y()));
            if (u < 0 || v < 0 || u >= K.width || v >= K.height) continue;
            samples.push_back({v * K.width + u, static_cast<float>(q.x()), static_cast<float>(q.y()),
                               static_cast<float>(q.z())});
        }
    }
    std::sort(samples.begin(), samples.end(), [](const Sample& a, const Sample& b) { return a.pixel < b.pixel; });
    FusedScan out;
    out.intrinsics = K;
    out.points = cv::Mat(K.height, K.width, CV_32FC3, cv::Scalar::all(0));
    out.samples = cv::Mat(K.height, K.width, CV_16U, cv::Scalar(0));
    std::vector<float> z, dev;
    for (size_t a = 0; a < samples.size();) {
        size_t e = a;
        while (e < samples.size() && samples[e].pixel == samples[a].pixel) ++e;
        const int n = static_cast<int>(e - a);
        if (n >= o.minSamples) {
            z.resize(n);
            for (int k = 0; k < n; ++k) z[k] = samples[a + k].z;
            std::nth_element(z.begin(), z.begin() + n / 2, z.end());
            const float med = z[n / 2];
            dev.resize(n);
            for (int k = 0; k < n; ++k) dev[k] = std::abs(samples[a + k].z - med);
            std::nth_element(dev.begin(), dev.begin() + n / 2, dev.end());
            const double gate = std::max(o.minOutlierGate, o.outlierSigmas * 1.4826 * dev[n / 2]);
            double sx = 0, sy = 0, sz = 0;
            int m = 0;
            for (int k = 0; k < n; ++k) {
                const Sample& s = samples[a + k];
                if (std::abs(s.z - med) > gate) continue;
                sx += s.x;
                sy += s.y;
                sz += s.z;
                ++m;
            }
            if (m >= o.minSamples) {
                const int v = samples[a].pixel / K.width, u = samples[a].pixel % K.width;
                out.points.at<cv::Vec3f>(v, u) = cv::Vec3f(static_cast<float>(sx / m), static_cast<float>(sy / m),
                                                           static_cast<float>(sz / m));
                out.samples.at<std::uint16_t>(v, u) = static_cast<std::uint16_t>(std::min(m, 65535));
                ++out.validPixels;
            }
        }
        a = e;
    }
    return out;
}

cv::Mat zOf(const FusedScan& s) {
    std::vector<cv::Mat> ch;
    cv::split(s.points, ch);
    return ch[2];
}

}  // namespace

ScanFusionResult fuseScans(const std::vector<Frame>& frames, const ScanFusionOptions& o) {
    if (o.referenceFrames < 1 || o.passes < 1 || o.minSamples < 1 || !(o.outlierSigmas > 0))
        throw InvalidInputError("fuseScans: referenceFrames, passes, minSamples must be >= 1 and outlierSigmas > 0");
    const size_t n = frames.size();
    ScanFusionResult res;
    res.poses.assign(n, Pose::Identity());
    res.used.assign(n, false);
    std::vector<cv::Mat> depth(n);
    std::vector<bool> usable(n, false);
    std::vector<std::string> reason(n);
    int ref = -1;
    Intrinsics K;
    for (size_t i = 0; i < n; ++i) {
        std::string why = screen(frames[i]);
        if (why.empty() && ref >= 0 && !(frames[i].intrinsics == K))
            why = "size or intrinsics differ from the frontal frame " + std::to_string(ref);
        cv::Mat d;
        if (why.empty()) {
            d = frames[i].depth;
            if (o.cropFace) {
                const FaceCropResult crop = cropFace(d, frames[i].intrinsics, o.crop);
                if (!crop.found) why = "no head found in the depth image";
                else d = applyCrop(d, crop);
            }
        }
        if (why.empty() && cv::countNonZero(d > 0) < o.minValidPixels)
            why = "only " + std::to_string(cv::countNonZero(d > 0)) + " valid depth pixels on the face";
        if (!why.empty()) {
            reason[i] = why;
            continue;
        }
        if (ref < 0) {
            ref = static_cast<int>(i);
            K = frames[i].intrinsics;
        }
        depth[i] = d;
        usable[i] = true;
    }
    auto finishSkipped = [&] {
        for (size_t i = 0; i < n; ++i)
            if (!res.used[i]) res.skipped.push_back("frame " + std::to_string(frames[i].index) + ": " + reason[i]);
    };
    if (ref < 0) {
        finishSkipped();
        return res;
    }

    // Frontal ICP target: motion-gated average of the first usable frames, aligned on the frontal one.
    std::vector<int> first;
    for (size_t i = 0; i < n && static_cast<int>(first.size()) < o.referenceFrames; ++i)
        if (usable[i]) first.push_back(static_cast<int>(i));
    TemporalFilterOptions tfo;
    tfo.frames = o.referenceFrames;
    TemporalDepthFilter tf(tfo);
    cv::Mat target;
    for (auto it = first.rbegin(); it != first.rend(); ++it) target = tf.push(depth[*it]);

    // ICP sources: every second pixel of each scan. (Sources from the 2x2-averaged
    // half-resolution depth drifted by several mm in tests, so raw pixels are used.)
    DepthToPointsOptions stride2;
    stride2.stride = 2;
    std::vector<std::vector<Eigen::Vector3f>> src(n);
    for (size_t i = 0; i < n; ++i) {
        if (!usable[i] || static_cast<int>(i) == ref) continue;
        const PointCloud c = depthToPoints(depth[i], K, stride2);
        src[i].reserve(c.size());
        for (int p = 0; p < c.size(); ++p) src[i].push_back(c.points.row(p).transpose().cast<float>());
    }
    const std::vector<Eigen::Vector3f> noNormals;
    double registrationSeconds = 0, fusionSeconds = 0;
    for (int pass = 0; pass < o.passes; ++pass) {
        const auto t0 = Clock::now();
        const DepthPyramid pyr(target, K, std::max(1, o.icp.levels));
        double rmseSum = 0;
        int rmseCount = 0;
        int prev = ref;
        std::fill(res.used.begin(), res.used.end(), false);
        res.used[ref] = true;
        for (size_t i = 0; i < n; ++i) {
            if (!usable[i] || static_cast<int>(i) == ref) continue;
            // Start from the last pose (pass 1: the previous scan's); fall back to identity only
            // when that start fails the acceptance test.
            std::vector<Pose> inits{pass > 0 ? res.poses[i] : res.poses[prev], Pose::Identity()};
            ProjectiveIcpResult best;
            bool have = false;
            const int minInliers = static_cast<int>(o.minInlierFraction * src[i].size());
            for (const Pose& init : inits) {
                if (have && best.correspondences >= std::max(minInliers, o.icp.minCorrespondences) &&
                    best.rmse <= o.maxIcpRmse)
                    break;
                const ProjectiveIcpResult r = projectiveIcp(src[i], noNormals, pyr, init, o.icp);
                res.icpIterations += r.iterations;
                const bool good = r.correspondences >= std::max(minInliers, o.icp.minCorrespondences);
                const bool bestGood = have && best.correspondences >= std::max(minInliers, o.icp.minCorrespondences);
                if (!have || (good && !bestGood) || (good == bestGood && r.rmse < best.rmse)) {
                    best = r;
                    have = true;
                }
            }
            const bool ok = best.correspondences >= std::max(minInliers, o.icp.minCorrespondences) &&
                            best.rmse <= o.maxIcpRmse && best.pose.matrix().allFinite();
            if (!ok) {
                std::ostringstream why;
                why << "ICP onto the frontal scan failed (" << best.correspondences << " of " << src[i].size()
                    << " points, rmse " << best.rmse * 1000 << " mm)";
                reason[i] = why.str();
                continue;
            }
            res.poses[i] = best.pose;
            res.used[i] = true;
            rmseSum += best.rmse;
            ++rmseCount;
            prev = static_cast<int>(i);
        }
        registrationSeconds += since(t0);
        const auto t1 = Clock::now();
        res.scan = merge(depth, res.used, res.poses, K, o);
        fusionSeconds += since(t1);
        res.meanIcpRmse = rmseCount ? rmseSum / rmseCount : 0.0;
        if (pass + 1 < o.passes) {
            target = zOf(res.scan);
            if (cv::countNonZero(target > 0) < o.minValidPixels) break;
        }
    }
    res.registrationSeconds = registrationSeconds;
    res.fusionSeconds = fusionSeconds;
    res.framesUsed = static_cast<int>(std::count(res.used.begin(), res.used.end(), true));
    res.scan.rgb = frames[ref].rgb;
    res.scan.landmarks = frames[ref].landmarks;
    finishSkipped();
    return res;
}

FaceMesh fusedScanMesh(const FusedScan& scan, double maxDepthJump) {
    if (scan.empty() || scan.points.empty()) throw InvalidInputError("fusedScanMesh: the fused scan is empty");
    const int W = scan.points.cols, H = scan.points.rows;
    cv::Mat index(H, W, CV_32S, cv::Scalar(-1));
    std::vector<Eigen::Vector3d> verts;
    for (int v = 0; v < H; ++v)
        for (int u = 0; u < W; ++u) {
            const cv::Vec3f p = scan.points.at<cv::Vec3f>(v, u);
            if (p[2] > 0) {
                index.at<int>(v, u) = static_cast<int>(verts.size());
                verts.emplace_back(p[0], p[1], p[2]);
            }
        }
    std::vector<Eigen::Vector3i> tris;
    auto addTri = [&](int a, int b, int c) {
        if (a < 0 || b < 0 || c < 0) return;
        const double za = verts[a].z(), zb = verts[b].z(), zc = verts[c].z();
        if (std::max({za, zb, zc}) - std::min({za, zb, zc}) > maxDepthJump) return;
        tris.emplace_back(a, c, b);  // counter-clockwise seen from the camera (outside of the face)
    };
    for (int v = 0; v + 1 < H; ++v)
        for (int u = 0; u + 1 < W; ++u) {
            const int a = index.at<int>(v, u), b = index.at<int>(v, u + 1), c = index.at<int>(v + 1, u),
                      d = index.at<int>(v + 1, u + 1);
            addTri(a, b, c);
            addTri(b, d, c);
        }
    FaceMesh m;
    m.units = "m";
    m.vertices.resize(static_cast<Eigen::Index>(verts.size()), 3);
    for (size_t i = 0; i < verts.size(); ++i) m.vertices.row(static_cast<Eigen::Index>(i)) = verts[i].transpose();
    m.triangles.resize(static_cast<Eigen::Index>(tris.size()), 3);
    for (size_t i = 0; i < tris.size(); ++i) m.triangles.row(static_cast<Eigen::Index>(i)) = tris[i].transpose();
    if (m.numTriangles() == 0) throw InvalidInputError("fusedScanMesh: the fused scan has no connected pixels");
    return m;
}

bool liftToScan(const FusedScan& scan, const Eigen::Vector2d& pixel, Eigen::Vector3d& point, int radius) {
    if (scan.empty() || !pixel.allFinite()) return false;
    const int u0 = static_cast<int>(std::lround(pixel.x())), v0 = static_cast<int>(std::lround(pixel.y()));
    std::vector<float> z;
    for (int v = v0 - radius; v <= v0 + radius; ++v)
        for (int u = u0 - radius; u <= u0 + radius; ++u) {
            if (u < 0 || v < 0 || u >= scan.points.cols || v >= scan.points.rows) continue;
            const float d = scan.points.at<cv::Vec3f>(v, u)[2];
            if (d > 0) z.push_back(d);
        }
    if (z.empty()) return false;
    std::nth_element(z.begin(), z.begin() + z.size() / 2, z.end());
    point = scan.intrinsics.unproject(pixel.x(), pixel.y(), z[z.size() / 2]);
    return true;
}

}  // namespace wrinkle
