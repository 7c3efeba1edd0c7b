// An independent "real performance" for the tracker benchmark (issue 19): a
// random ICT-FaceKit identity performing FACS-like co-activated expressions,
// seen by a Kinect-v1-like camera. It shares nothing with the tracker's
// assumptions or the face lab's sequence code (track_sequence.hpp,
// facelab/capture_sequence.cpp, render/): its own weight and head-motion
// model, its own z-buffer rasterizer and its own depth noise.
//
// Weights: per-shape baselines that never fall to 0 (a few at 0.15-0.25), slow
// per-shape drift, and scripted FACS-like events with raised-cosine envelopes:
// smiles (mouthSmile + cheekSquint + eyeSquint + dimples, asymmetric),
// surprise (browInnerUp + browOuterUp + eyeWide + jawOpen + mouthLowerDown),
// speech at 3-5 Hz (jawOpen cycles with mouthLowerDown, mouthFunnel /
// mouthPucker vowels, mouthClose / mouthPress closures, mouthRollLower),
// laughs, frowns, asymmetric brows, gaze shifts, cheek puffs, 4-6-frame blinks
// and one wink. Head: a smooth random walk (sum of random low-frequency terms,
// nods during speech) with about 11 deg and 3.6 cm of range.
//
// Camera: 640x480, f = 525 (or any Intrinsics), head at 0.7 m. Depth: the mesh
// rasterized (perspective-correct z), Kinect v1 noise after Nguyen et al. 2012
// (axial sigma 1.2 mm + 1.9 mm (z - 0.4)^2 + an incidence-angle term, spatially
// correlated), 1/8-pixel disparity quantization (b = 7.5 cm, f = 580 px),
// holes at grazing angles (random, > 70 deg), projector shadows beside depth
// edges, eye and mouth openings as holes (the mesh has none there). RGB: a
// Lambertian render with a skin albedo, darker lips and brows.
#pragma once

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "wrinkle/camera.hpp"
#include "wrinkle/capture/frame.hpp"
#include "wrinkle/facelab/ict_rig.hpp"
#include "wrinkle/rig.hpp"

namespace wrinkle::bench {

struct RealPerformanceOptions {
    int frames = 335;
    double fps = 30.0;
    double distance = 0.7;       // m
    int identityModes = 5;       // random ICT identity from this many modes
    double identityScale = 3.0;  // coefficient scale (uniform in [-scale, scale]); 3: the generic rig costs ~6 mm
    bool noise = true;
    double yawRangeDeg = 11.0, pitchRangeDeg = 7.0, rollRangeDeg = 4.0;  // peak-to-peak
    double translationRangeMm = 36.0;                                    // peak-to-peak along x
    unsigned seed = 19;
    Intrinsics intrinsics = Intrinsics::kinect();
    /// > 0: the person's expressions are not the template's: each delta is scaled per
    /// vertex by 1 + expressionVariation * g(x), g a smooth random field of the neutral
    /// position in [-1, 1] (wavelengths 4-10 cm, its own per shape), so that a rig
    /// built from the template's deltas alone is measurably wrong (mixIdentity keeps
    /// the template's deltas unchanged, which a template-transfer rig would match exactly).
    double expressionVariation = 0.0;
};

/// What the renderer makes of one frame.
struct RenderedFrame {
    cv::Mat depth;  // CV_32F metres, 0 = hole
    cv::Mat rgb;    // CV_8UC3 BGR
};

class RealPerformance {
public:
    /// `generic`: the ICT rig (loadIctRig); `ictDir`: its folder (identity modes).
    RealPerformance(const Rig& generic, const std::string& ictDir, const RealPerformanceOptions& o) : o_(o) {
        std::mt19937 rng(o.seed);
        std::uniform_real_distribution<double> U(-1, 1);
        Eigen::VectorXd c(o.identityModes);
        for (int k = 0; k < c.size(); ++k) c[k] = o.identityScale * U(rng);
        identity_ = c;
        person_ = mixIdentity(generic, ictDir, c);
        s_ = 0.01;  // ICT: centimetres
        if (person_.neutral.units == "mm") s_ = 0.001;
        if (person_.neutral.units == "m") s_ = 1.0;
        makeWeights(rng);
        makePoses(rng);
        skinAlbedo();
        if (o.expressionVariation > 0) varyExpressions(o.expressionVariation, o.seed + 1000u);
    }

    const Rig& person() const { return person_; }
    const Eigen::VectorXd& identity() const { return identity_; }
    int size() const { return o_.frames; }
    double time(int i) const { return 1.0 + i / o_.fps; }
    double metresPerUnit() const { return s_; }
    const Eigen::VectorXd& weights(int i) const { return weights_[i]; }
    const Pose& pose(int i) const { return poses_[i]; }
    /// Shapes of the person's rig with weight > 0.01 somewhere.
    int drivenShapes() const {
        int c = 0;
        for (int k = 0; k < person_.numShapes(); ++k) {
            double m = 0;
            for (const auto& w : weights_) m = std::max(m, w[k]);
            c += m > 0.01;
        }
        return c;
    }

    Frame frame(int i) const {
        const RenderedFrame rf = render(i);
        Frame f;
        f.index = i;
        f.timestamp = time(i);
        f.intrinsics = o_.intrinsics;
        f.depth = rf.depth;
        f.rgb = rf.rgb;
        return f;
    }

    /// True mesh of frame i in camera space, metres (#V x 3).
    Eigen::MatrixX3d cameraVertices(int i) const {
        const Eigen::MatrixX3d E = person_.reconstruct(weights_[i]);
        Eigen::MatrixX3d P(E.rows(), 3);
        for (int v = 0; v < E.rows(); ++v) P.row(v) = (poses_[i] * (s_ * E.row(v).transpose())).transpose();
        return P;
    }

    RenderedFrame render(int i) const {
        const Intrinsics& k = o_.intrinsics;
        const Eigen::MatrixX3d P = cameraVertices(i);
        const Eigen::MatrixX3i& T = person_.neutral.triangles;
        cv::Mat z(k.height, k.width, CV_32F, cv::Scalar(0));
        cv::Mat tri(k.height, k.width, CV_32S, cv::Scalar(-1));
        std::vector<Eigen::Vector2d> uv(P.rows());
        for (int v = 0; v < P.rows(); ++v) uv[v] = k.project(P.row(v).transpose());
        // z-buffer: perspective-correct depth (1/z is affine in screen space).
        for (int t = 0; t < T.rows(); ++t) {
            const int a = T(t, 0), b = T(t, 1), c = T(t, 2);
            if (P(a, 2) < 0.1 || P(b, 2) < 0.1 || P(c, 2) < 0.1) continue;
            const Eigen::Vector2d &pa = uv[a], &pb = uv[b], &pc = uv[c];
            const double area = (pb - pa).x() * (pc - pa).y() - (pb - pa).y() * (pc - pa).x();
            if (std::abs(area) < 1e-9) continue;
            const int u0 = std::max(0, (int)std::ceil(std::min({pa.x(), pb.x(), pc.x()})));
            const int u1 = std::min(k.width - 1, (int)std::floor(std::max({pa.x(), pb.x(), pc.x()})));
            const int v0 = std::max(0, (int)std::ceil(std::min({pa.y(), pb.y(), pc.y()})));
            const int v1 = std::min(k.height - 1, (int)std::floor(std::max({pa.y(), pb.y(), pc.y()})));
            const double iza = 1 / P(a, 2), izb = 1 / P(b, 2), izc = 1 / P(c, 2);
            for (int y = v0; y <= v1; ++y)
                for (int x = u0; x <= u1; ++x) {
                    const Eigen::Vector2d q(x, y);
                    const double w0 = ((pb - q).x() * (pc - q).y() - (pb - q).y() * (pc - q).x()) / area;
                    const double w1 = ((pc - q).x() * (pa - q).y() - (pc - q).y() * (pa - q).x()) / area;
                    const double w2 = 1 - w0 - w1;
                    if (w0 < 0 || w1 < 0 || w2 < 0) continue;
                    const float depth = static_cast<float>(1 / (w0 * iza + w1 * izb + w2 * izc));
                    float& zz = z.at<float>(y, x);
                    if (zz == 0 || depth < zz) zz = depth, tri.at<int>(y, x) = t;
                }
        }
        RenderedFrame out;
        out.rgb = cv::Mat(k.height, k.width, CV_8UC3, cv::Scalar(70, 80, 90));
        const Eigen::Vector3d light = Eigen::Vector3d(-0.3, -0.5, -1).normalized();  // toward the light, camera frame
        cv::Mat cosv(k.height, k.width, CV_32F, cv::Scalar(0));
        for (int y = 0; y < k.height; ++y)
            for (int x = 0; x < k.width; ++x) {
                const int t = tri.at<int>(y, x);
                if (t < 0) continue;
                const Eigen::Vector3d A = P.row(T(t, 0)), B = P.row(T(t, 1)), C = P.row(T(t, 2));
                Eigen::Vector3d n = (B - A).cross(C - A).normalized();
                const Eigen::Vector3d ray = k.unproject(x, y, 1.0).normalized();
                if (n.dot(ray) > 0) n = -n;  // toward the camera
                cosv.at<float>(y, x) = static_cast<float>(-n.dot(ray));
                const double shade = 0.25 + 0.75 * std::max(0.0, n.dot(light));
                const Eigen::Vector3d al = (albedo_[T(t, 0)] + albedo_[T(t, 1)] + albedo_[T(t, 2)]) / 3;
                for (int ch = 0; ch < 3; ++ch)
                    out.rgb.at<cv::Vec3b>(y, x)[ch] = cv::saturate_cast<uchar>(255 * shade * al[ch]);
            }
        out.depth = o_.noise ? kinectV1(z, cosv, i) : z;
        return out;
    }

    /// Writes a TUM RGB-D folder (rgb/, depth/ at 5000 per metre, rgb.txt,
    /// depth.txt, groundtruth.txt = head pose in the camera frame, weights.csv,
    /// intrinsics.json, person.json = the identity coefficients).
    void writeTum(const std::string& dir) const {
        namespace fs = std::filesystem;
        fs::create_directories(dir + "/rgb");
        fs::create_directories(dir + "/depth");
        std::ofstream rgbTxt(dir + "/rgb.txt"), depthTxt(dir + "/depth.txt"), gt(dir + "/groundtruth.txt"),
            wcsv(dir + "/weights.csv");
        rgbTxt << "# color images\n# timestamp filename\n";
        depthTxt << "# depth maps\n# timestamp filename\n";
        gt << "# head pose in the camera frame (head -> camera, metres)\n# timestamp tx ty tz qx qy qz qw\n";
        wcsv << "timestamp";
        for (const auto& n : person_.names) wcsv << "," << n;
        wcsv << "\n";
        char name[64];
        for (int i = 0; i < size(); ++i) {
            const RenderedFrame rf = render(i);
            std::snprintf(name, sizeof name, "%.6f", time(i));
            cv::Mat d16;
            rf.depth.convertTo(d16, CV_16U, 5000.0);
            cv::imwrite(dir + "/depth/" + name + ".png", d16);
            cv::imwrite(dir + "/rgb/" + name + ".png", rf.rgb);
            rgbTxt << name << " rgb/" << name << ".png\n";
            depthTxt << name << " depth/" << name << ".png\n";
            const Eigen::Quaterniond q(poses_[i].linear());
            const Eigen::Vector3d t = poses_[i].translation();
            gt << name << " " << t.x() << " " << t.y() << " " << t.z() << " " << q.x() << " " << q.y() << " " << q.z()
               << " " << q.w() << "\n";
            wcsv << name;
            for (int k = 0; k < weights_[i].size(); ++k) wcsv << "," << weights_[i][k];
            wcsv << "\n";
        }
        const Intrinsics& k = o_.intrinsics;
        nlohmann::json j = {{"fx", k.fx}, {"fy", k.fy}, {"cx", k.cx}, {"cy", k.cy}, {"width", k.width}, {"height", k.height}};
        std::ofstream(dir + "/intrinsics.json") << j.dump(2) << "\n";
        nlohmann::json p;
        p["identity_coefficients"] = std::vector<double>(identity_.data(), identity_.data() + identity_.size());
        p["seed"] = o_.seed;
        std::ofstream(dir + "/person.json") << p.dump(2) << "\n";
    }

private:
    // Per-shape smooth gain field (RealPerformanceOptions::expressionVariation); its own
    // random stream, so the weights and poses of a seed do not change with it.
    void varyExpressions(double amount, unsigned seed) {
        std::mt19937 rng(seed);
        std::uniform_real_distribution<double> U(0, 1);
        const Eigen::MatrixX3d& X = person_.neutral.vertices;
        const double unitM = s_;
        for (auto& d : person_.deltas) {
            Eigen::Vector3d dir[3];
            double freq[3], phase[3];
            for (int t = 0; t < 3; ++t) {
                dir[t] = Eigen::Vector3d(U(rng) - 0.5, U(rng) - 0.5, U(rng) - 0.5).normalized();
                const double wavelengthM = 0.04 + 0.06 * U(rng);
                freq[t] = 2 * M_PI / wavelengthM;
                phase[t] = 2 * M_PI * U(rng);
            }
            for (int v = 0; v < X.rows(); ++v) {
                const Eigen::Vector3d x = unitM * X.row(v).transpose();
                double g = 0;
                for (int t = 0; t < 3; ++t) g += std::sin(freq[t] * dir[t].dot(x) + phase[t]) / 3.0;
                d.row(v) *= 1.0 + amount * g;
            }
        }
    }

    // ---- weights -------------------------------------------------------------
    // Raised-cosine envelope: 0 before t0, rises over `a`, holds `h`, falls over `r`.
    static double envelope(double t, double t0, double a, double h, double r) {
        if (t <= t0 || t >= t0 + a + h + r) return 0;
        if (t < t0 + a) return 0.5 - 0.5 * std::cos(M_PI * (t - t0) / a);
        if (t < t0 + a + h) return 1;
        return 0.5 + 0.5 * std::cos(M_PI * (t - t0 - a - h) / r);
    }

    void add(std::vector<std::vector<double>>& W, const std::string& name, int f, double v) const {
        const int k = person_.find(name);
        if (k >= 0) W[f][k] += v;
    }

    void makeWeights(std::mt19937& rng) {
        const int F = o_.frames, n = person_.numShapes();
        std::uniform_real_distribution<double> U(0, 1);
        std::normal_distribution<double> N(0, 1);
        std::vector<std::vector<double>> W(F, std::vector<double>(n, 0.0));
        // Baselines: small everywhere, a few resting tensions 0.15-0.25.
        std::vector<double> base(n);
        for (int k = 0; k < n; ++k) base[k] = 0.01 + 0.07 * U(rng);
        for (const char* s : {"browInnerUp_L", "browInnerUp_R", "mouthSmile_L", "eyeSquint_L", "eyeSquint_R",
                              "mouthShrugUpper", "mouthRollLower", "cheekSquint_L", "mouthPress_L", "browDown_R",
                              "eyeLookDown_L", "eyeLookDown_R", "mouthClose", "jawOpen"}) {
            const int k = person_.find(s);
            if (k >= 0) base[k] = 0.15 + 0.12 * U(rng);
        }
        // Slow drift: a smoothed random walk per shape (about +-0.03).
        for (int k = 0; k < n; ++k) {
            double x = 0, v = 0;
            for (int f = 0; f < F; ++f) {
                v = 0.9 * v + 0.004 * N(rng);
                x = 0.97 * x + v;
                W[f][k] += base[k] + std::clamp(x, -0.03, 0.05);
            }
        }
        auto jitter = [&](double a, double b) { return a + (b - a) * U(rng); };
        const double T = F / o_.fps;
        // A scripted repertoire repeated with random timing and strength.
        double t = jitter(0.1, 0.4);
        int kind = static_cast<int>(U(rng) * 3);
        while (t < T) {
            const int e = kind++ % 8;
            if (e == 0 || e == 5) {  // smile (5: laugh = smile + open jaw)
                const double A = jitter(0.75, 1.0), asym = jitter(-0.15, 0.15), a = jitter(0.25, 0.4), h = jitter(0.5, 1.0),
                             r = jitter(0.3, 0.5);
                for (int f = 0; f < F; ++f) {
                    const double en = A * envelope(f / o_.fps, t, a, h, r);
                    if (en <= 0) continue;
                    add(W, "mouthSmile_L", f, en * (1 + asym));
                    add(W, "mouthSmile_R", f, en * (1 - asym));
                    add(W, "cheekSquint_L", f, 0.75 * en);
                    add(W, "cheekSquint_R", f, 0.7 * en);
                    add(W, "eyeSquint_L", f, 0.6 * en);
                    add(W, "eyeSquint_R", f, 0.55 * en);
                    add(W, "mouthDimple_L", f, 0.3 * en);
                    add(W, "mouthDimple_R", f, 0.25 * en);
                    add(W, "mouthUpperUp_L", f, 0.2 * en);
                    add(W, "mouthUpperUp_R", f, 0.2 * en);
                    if (e == 5) {
                        const double ph = 0.5 + 0.5 * std::sin(2 * M_PI * 4.5 * f / o_.fps);  // laughing bursts
                        add(W, "jawOpen", f, en * (0.65 + 0.3 * ph));
                        add(W, "mouthLowerDown_L", f, en * (0.6 + 0.35 * ph));
                        add(W, "mouthLowerDown_R", f, en * (0.55 + 0.35 * ph));
                        add(W, "mouthStretch_L", f, 0.3 * en);
                        add(W, "mouthStretch_R", f, 0.3 * en);
                    }
                }
                t += a + h + r + jitter(0.0, 0.3);
            } else if (e == 1 || e == 6) {  // speech: 3-5 Hz syllables
                const double dur = jitter(1.5, 2.5), hz = jitter(3.0, 5.0);
                const int syll = static_cast<int>(dur * hz) + 1;
                for (int s = 0; s < syll; ++s) {
                    const double ts = t + s / hz, len = 1 / hz;
                    const double open = jitter(0.35, 0.9);
                    const int vowel = static_cast<int>(U(rng) * 4);  // 0 a, 1 o/u, 2 e/i, 3 closure (m/b/p)
                    for (int f = 0; f < F; ++f) {
                        const double tt = f / o_.fps;
                        if (tt < ts || tt > ts + len) continue;
                        const double ph = std::sin(M_PI * (tt - ts) / len);
                        const double en = ph * ph;
                        add(W, "jawOpen", f, open * en * (vowel == 3 ? 0.4 : 1.0));
                        add(W, "mouthLowerDown_L", f, 0.9 * open * en * (vowel == 0 || vowel == 2 ? 1.0 : 0.4));
                        add(W, "mouthLowerDown_R", f, 0.85 * open * en * (vowel == 0 || vowel == 2 ? 1.0 : 0.4));
                        if (vowel == 1) add(W, "mouthFunnel", f, 0.8 * en), add(W, "mouthPucker", f, 0.5 * en);
                        if (vowel == 2) add(W, "mouthStretch_L", f, 0.4 * en), add(W, "mouthStretch_R", f, 0.4 * en);
                        if (vowel == 3) {
                            add(W, "mouthClose", f, 0.9 * open * en);
                            add(W, "mouthPress_L", f, 0.4 * en);
                            add(W, "mouthPress_R", f, 0.4 * en);
                            add(W, "mouthRollLower", f, 0.3 * en);
                        }
                        add(W, "mouthUpperUp_L", f, 0.25 * en * open);
                        add(W, "mouthUpperUp_R", f, 0.25 * en * open);
                    }
                }
                t += dur + jitter(0.1, 0.4);
            } else if (e == 2) {  // surprise
                const double A = jitter(0.85, 1.0), a = jitter(0.15, 0.3), h = jitter(0.4, 0.8), r = jitter(0.4, 0.6);
                for (int f = 0; f < F; ++f) {
                    const double en = A * envelope(f / o_.fps, t, a, h, r);
                    if (en <= 0) continue;
                    add(W, "browInnerUp_L", f, 0.9 * en);
                    add(W, "browInnerUp_R", f, 0.9 * en);
                    add(W, "browOuterUp_L", f, 0.85 * en);
                    add(W, "browOuterUp_R", f, 0.8 * en);
                    add(W, "eyeWide_L", f, 0.95 * en);
                    add(W, "eyeWide_R", f, 0.9 * en);
                    add(W, "jawOpen", f, 0.95 * en);
                    add(W, "mouthLowerDown_L", f, 0.85 * en);
                    add(W, "mouthLowerDown_R", f, 0.8 * en);
                    add(W, "mouthFunnel", f, 0.3 * en);
                }
                t += a + h + r + jitter(0.1, 0.3);
            } else if (e == 3) {  // asymmetric brows (skeptical) + gaze shift
                const double a = jitter(0.2, 0.35), h = jitter(0.5, 0.9), r = jitter(0.3, 0.5);
                const bool left = U(rng) < 0.5;
                for (int f = 0; f < F; ++f) {
                    const double en = envelope(f / o_.fps, t, a, h, r);
                    if (en <= 0) continue;
                    add(W, left ? "browDown_L" : "browDown_R", f, 0.7 * en);
                    add(W, left ? "browOuterUp_R" : "browOuterUp_L", f, 0.75 * en);
                    add(W, left ? "eyeSquint_L" : "eyeSquint_R", f, 0.4 * en);
                    add(W, "eyeLookOut_L", f, 0.5 * en);
                    add(W, "eyeLookIn_R", f, 0.5 * en);
                    add(W, left ? "mouthLeft" : "mouthRight", f, 0.35 * en);
                    add(W, left ? "jawLeft" : "jawRight", f, 0.2 * en);
                }
                t += a + h + r;
            } else if (e == 4) {  // frown / disgust
                const double a = jitter(0.25, 0.4), h = jitter(0.4, 0.8), r = jitter(0.3, 0.5);
                for (int f = 0; f < F; ++f) {
                    const double en = envelope(f / o_.fps, t, a, h, r);
                    if (en <= 0) continue;
                    add(W, "browDown_L", f, 0.8 * en);
                    add(W, "browDown_R", f, 0.75 * en);
                    add(W, "noseSneer_L", f, 0.5 * en);
                    add(W, "noseSneer_R", f, 0.45 * en);
                    add(W, "mouthFrown_L", f, 0.6 * en);
                    add(W, "mouthFrown_R", f, 0.55 * en);
                    add(W, "mouthShrugLower", f, 0.5 * en);
                    add(W, "mouthPress_L", f, 0.3 * en);
                    add(W, "mouthPress_R", f, 0.3 * en);
                    add(W, "eyeSquint_L", f, 0.3 * en);
                    add(W, "eyeSquint_R", f, 0.3 * en);
                }
                t += a + h + r;
            } else {  // cheek puff / pucker, eyes down
                const double a = jitter(0.25, 0.4), h = jitter(0.3, 0.6), r = jitter(0.3, 0.4);
                for (int f = 0; f < F; ++f) {
                    const double en = envelope(f / o_.fps, t, a, h, r);
                    if (en <= 0) continue;
                    add(W, "cheekPuff_L", f, 0.7 * en);
                    add(W, "cheekPuff_R", f, 0.7 * en);
                    add(W, "mouthPucker", f, 0.6 * en);
                    add(W, "mouthRollUpper", f, 0.3 * en);
                    add(W, "mouthShrugUpper", f, 0.3 * en);
                    add(W, "eyeLookDown_L", f, 0.5 * en);
                    add(W, "eyeLookDown_R", f, 0.5 * en);
                    add(W, "eyeLookUp_L", f, 0.05 * en);
                    add(W, "jawForward", f, 0.3 * en);
                }
                t += a + h + r;
            }
        }
        // Blinks: 4-6 frames (close, shut, open), every 1.5-4 s; one wink.
        double tb = jitter(0.5, 1.5);
        bool winked = false;
        while (tb < T) {
            const int len = 4 + static_cast<int>(U(rng) * 3);
            const int f0 = static_cast<int>(tb * o_.fps);
            const bool wink = !winked && tb > 0.4 * T;
            for (int j = 0; j < len && f0 + j < F; ++j) {
                const double x = (j + 0.5) / len, en = std::sin(M_PI * x);
                const double v = std::min(1.0, 1.15 * en);
                add(W, "eyeBlink_L", f0 + j, v);
                if (!wink) add(W, "eyeBlink_R", f0 + j, 0.95 * v);
                else add(W, "eyeSquint_R", f0 + j, 0.3 * v), add(W, "cheekSquint_L", f0 + j, 0.3 * v);
            }
            winked = winked || wink;
            tb += jitter(1.5, 4.0);
        }
        // ARKit has no pupil or cheek-raiser shapes: those ICT shapes stay at 0 (53 driven).
        for (const char* s : {"PupilDilate_L", "PupilDilate_R", "cheekRaiser_L", "cheekRaiser_R"}) {
            const int k = person_.find(s);
            if (k >= 0)
                for (int f = 0; f < F; ++f) W[f][k] = 0;
        }
        weights_.resize(F);
        for (int f = 0; f < F; ++f) {
            weights_[f].resize(n);
            for (int k = 0; k < n; ++k) weights_[f][k] = std::clamp(W[f][k], 0.0, 1.0);
        }
    }

    // ---- head motion -----------------------------------------------------------
    void makePoses(std::mt19937& rng) {
        const int F = o_.frames;
        std::uniform_real_distribution<double> U(0, 1);
        // Six channels, each a sum of 3 random low-frequency terms (0.08-0.6 Hz) normalized to
        // its range, plus small nods at 2-3 Hz.
        std::vector<std::vector<double>> ch(6, std::vector<double>(F, 0.0));
        for (int c = 0; c < 6; ++c) {
            double fr[3], ph[3], am[3];
            for (int j = 0; j < 3; ++j) fr[j] = 0.08 + 0.5 * U(rng), ph[j] = 2 * M_PI * U(rng), am[j] = 0.3 + U(rng);
            double lo = 1e9, hi = -1e9;
            for (int f = 0; f < F; ++f) {
                double v = 0;
                for (int j = 0; j < 3; ++j) v += am[j] * std::sin(2 * M_PI * fr[j] * f / o_.fps + ph[j]);
                ch[c][f] = v, lo = std::min(lo, v), hi = std::max(hi, v);
            }
            for (int f = 0; f < F; ++f) ch[c][f] = (ch[c][f] - lo) / std::max(1e-9, hi - lo) - 0.5;  // [-0.5, 0.5]
        }
        const double nodHz = 2 + U(rng);
        poses_.resize(F);
        const double d2r = M_PI / 180;
        for (int f = 0; f < F; ++f) {
            const double yaw = o_.yawRangeDeg * ch[0][f];
            const double pitch = o_.pitchRangeDeg * ch[1][f] + 0.6 * std::sin(2 * M_PI * nodHz * f / o_.fps);
            const double roll = o_.rollRangeDeg * ch[2][f];
            Pose p = Pose::Identity();
            // Rig frame (x left of the subject, y up, z out of the face) to camera (y down, z forward),
            // rotating about a neck pivot 9 cm behind and 6 cm below the face origin.
            const Eigen::Matrix3d R = Eigen::Vector3d(1, -1, -1).asDiagonal() *
                                      (Eigen::AngleAxisd(yaw * d2r, Eigen::Vector3d::UnitY()) *
                                       Eigen::AngleAxisd(pitch * d2r, Eigen::Vector3d::UnitX()) *
                                       Eigen::AngleAxisd(roll * d2r, Eigen::Vector3d::UnitZ()))
                                          .toRotationMatrix();
            const Eigen::Vector3d pivot(0, -0.06, -0.09);
            const double tr = o_.translationRangeMm * 1e-3;
            const Eigen::Vector3d t(tr * ch[3][f], 0.5 * tr * ch[4][f], o_.distance + 0.6 * tr * ch[5][f]);
            p.linear() = R;
            p.translation() = t + Eigen::Vector3d(1, -1, -1).asDiagonal() * pivot - R * pivot;
            poses_[f] = p;
        }
    }

    // ---- appearance and noise --------------------------------------------------------
    void skinAlbedo() {
        // BGR skin, darker lips (near the mouth landmarks) and brows (near the brow landmarks).
        const Eigen::MatrixX3d& V = person_.neutral.vertices;
        albedo_.assign(V.rows(), Eigen::Vector3d(0.55, 0.65, 0.85));
        const auto& L = person_.landmarkVertices;
        if (L.size() != 68) return;
        const double r = 0.6 / s_ * 0.01;  // 6 mm
        for (int v = 0; v < V.rows(); ++v) {
            double dl = 1e9, db = 1e9;
            for (int l = 48; l < 68; ++l) dl = std::min(dl, (V.row(v) - V.row(L[l])).norm());
            for (int l = 17; l < 27; ++l) db = std::min(db, (V.row(v) - V.row(L[l])).norm());
            if (dl < r) albedo_[v] = Eigen::Vector3d(0.35, 0.35, 0.7);
            if (db < r) albedo_[v] = Eigen::Vector3d(0.2, 0.22, 0.25);
        }
    }

    cv::Mat kinectV1(const cv::Mat& z, const cv::Mat& cosv, int frame) const {
        std::mt19937 rng(o_.seed * 2654435761u + static_cast<unsigned>(frame) * 40503u + 1u);
        std::normal_distribution<float> N(0.f, 1.f);
        std::uniform_real_distribution<float> U(0.f, 1.f);
        const int H = z.rows, Wd = z.cols;
        // Spatially correlated unit noise: white noise on a 3-px grid, bilinear, mixed with white.
        const int gh = H / 3 + 2, gw = Wd / 3 + 2;
        cv::Mat g(gh, gw, CV_32F);
        for (int y = 0; y < gh; ++y)
            for (int x = 0; x < gw; ++x) g.at<float>(y, x) = N(rng);
        const double bf = 0.075 * 580.0;  // baseline x focal (m px)
        cv::Mat out(H, Wd, CV_32F, cv::Scalar(0));
        for (int y = 0; y < H; ++y)
            for (int x = 0; x < Wd; ++x) {
                const float d = z.at<float>(y, x);
                if (!(d > 0)) continue;
                // Projector shadow: a nearer surface within 4 px to the right hides this pixel.
                bool shadow = false;
                for (int j = 1; j <= 4 && x + j < Wd; ++j) {
                    const float dj = z.at<float>(y, x + j);
                    if (dj > 0 && dj < d - 0.012f) shadow = true;
                }
                if (shadow) continue;
                const double c = std::clamp<double>(cosv.at<float>(y, x), 1e-3, 1.0), th = std::acos(c);
                // Holes at grazing angles: none below 70 deg, certain beyond 82 deg.
                const double pHole = std::clamp((th * 180 / M_PI - 70) / 12.0, 0.0, 1.0);
                if (U(rng) < pHole) continue;
                const double sig = 0.0012 + 0.0019 * (d - 0.4) * (d - 0.4) +
                                   0.0001 / std::sqrt(d) * th * th / std::pow(M_PI / 2 - std::min(th, 1.5), 2);
                const float gx = x / 3.f, gy = y / 3.f;
                const int x0 = static_cast<int>(gx), y0 = static_cast<int>(gy);
                const float fx = gx - x0, fy = gy - y0;
                const float corr = (1 - fx) * (1 - fy) * g.at<float>(y0, x0) + fx * (1 - fy) * g.at<float>(y0, x0 + 1) +
                                   (1 - fx) * fy * g.at<float>(y0 + 1, x0) + fx * fy * g.at<float>(y0 + 1, x0 + 1);
                const double e = sig * (0.8 * corr / 0.67 + 0.6 * N(rng));  // bilinear shrinks the spread to ~0.67
                const double zn = d + e;
                // 1/8-pixel disparity quantization.
                const double disp = std::round(8 * bf / zn) / 8;
                out.at<float>(y, x) = static_cast<float>(bf / disp);
            }
        return out;
    }

    RealPerformanceOptions o_;
    Rig person_;
    Eigen::VectorXd identity_;
    double s_ = 0.01;
    std::vector<Eigen::VectorXd> weights_;
    std::vector<Pose> poses_;
    std::vector<Eigen::Vector3d> albedo_;
};

}  // namespace wrinkle::bench
