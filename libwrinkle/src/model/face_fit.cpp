// Morphable face fit to 68 landmarks: identity + bounded expressions + pose + focal (projected Levenberg-Marquardt).
#include "wrinkle/model/face_fit.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "model/detail_outline.hpp"
#include "model/detail_shading.hpp"
#include "model/detail_silhouette.hpp"
#include "wrinkle/error.hpp"

namespace wrinkle {

namespace {

using Clock = std::chrono::steady_clock;

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
    Eigen::Matrix3d s;
    s << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
    return s;
}

Eigen::Matrix3d expSo3(const Eigen::Vector3d& w) {
    const double a = w.norm();
    if (a < 1e-12) return Eigen::Matrix3d::Identity();
    return Eigen::AngleAxisd(a, w / a).toRotationMatrix();
}

/// The unknowns: identity c (K), expression w (E), head pose (R, t) and log focal.
struct State {
    Eigen::VectorXd c, w;
    Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
    Eigen::Vector3d t = Eigen::Vector3d::Zero();
    double logFocal = 0;
};

/// One residual block's target: a vertex and its image point, with a weight (1/sigma).
struct Target {
    int vertex;
    Eigen::Vector2d pixel;
    double weight;
};
/// A depth target: a vertex, the depth image's point under it and the vertex normal (camera
/// frame, metres), for a point-to-plane residual.
struct DepthTarget {
    int vertex;
    Eigen::Vector3d point, normal;
    double weight;
};
/// An outline target: a vertex on the model's silhouette, the photo's edge point across it and
/// the contour's image normal, for a point-to-line residual (the edge runs along the contour).
struct LineTarget {
    int vertex;
    Eigen::Vector2d pixel, normal;
    double weight;
};
/// Every residual block of one solve.
/// A shading target: a visible skin vertex whose photo intensity the light predicts from its normal.
struct ShadeTarget {
    int vertex;
    double weight;
    double albedo = 1.0;  ///< the skin's local albedo there relative to the light's (shadingAlbedoSmooth)
};
struct Targets {
    std::vector<Target> points;
    std::vector<LineTarget> lines;
    std::vector<DepthTarget> depth;
    std::vector<ShadeTarget> shade;
    std::vector<int> shadeVertices;  ///< the shade targets' one-rings (the vertices their normals read)
    const detail::ShadingImage* image = nullptr;  ///< the photo's shading (with `shade`)
    Eigen::Matrix<double, 9, 1> light = Eigen::Matrix<double, 9, 1>::Zero();  ///< camera-frame SH light
};

class Problem {
public:
    Problem(const FaceModel& m, int K, const Intrinsics& k, double mpu, double f0, const FaceFitOptions& o)
        : m_(m), K_(K), E_(o.fitExpressions ? m.rig.numShapes() : 0), k_(k), mpu_(mpu), f0_(f0), o_(o),
          idSigma_(o.identitySigma) {
        if (!o.image.empty() && o.shadingWeight > 0) {
            vertexTriangles_.resize(size_t(m.numVertices()));
            for (Eigen::Index f = 0; f < m.rig.neutral.triangles.rows(); ++f)
                for (int c = 0; c < 3; ++c) vertexTriangles_[size_t(m.rig.neutral.triangles(f, c))].push_back(int(f));
            // the shape basis with each vertex's coefficients side by side (the shading term reads
            // whole one-rings of vertices: a contiguous block per vertex instead of K + E matrices)
            basis_.resize(K_ + E_, 3 * Eigen::Index(m.numVertices()));
            for (int k = 0; k < K_; ++k)
                for (int v = 0; v < m.numVertices(); ++v) basis_.block<1, 3>(k, 3 * v) = m.identityModes[k].row(v);
            for (int i = 0; i < E_; ++i)
                for (int v = 0; v < m.numVertices(); ++v) basis_.block<1, 3>(K_ + i, 3 * v) = m.rig.deltas[i].row(v);
        }
    }

    /// The vertices the shading term reads: the one-rings of the targets' vertices.
    std::vector<int> ringVertices(const std::vector<int>& targets) const {
        std::vector<int> out;
        const Eigen::MatrixX3i& T = m_.rig.neutral.triangles;
        for (int v : targets)
            for (int f : vertexTriangles_[size_t(v)])
                for (int c = 0; c < 3; ++c) out.push_back(T(f, c));
        std::sort(out.begin(), out.end());
        out.erase(std::unique(out.begin(), out.end()), out.end());
        return out;
    }
    /// modelPoint() of `vertices` into pos_ through the side-by-side basis (shading term).
    void shadePositions(const State& s, const std::vector<int>& vertices) const {
        if (pos_.rows() != m_.numVertices()) pos_.setZero(m_.numVertices(), 3);
        Eigen::VectorXd theta(K_ + E_);
        theta << s.c, s.w;
        for (int v : vertices)
            pos_.row(v) = mpu_ * (m_.rig.neutral.vertices.row(v) +
                                  (basis_.middleCols<3>(3 * Eigen::Index(v)).transpose() * theta).transpose());
    }

    /// The area-weighted normal (unnormalized, head frame, metres^2) of vertex v in state s.
    /// (from pos_, filled by shadePositions())
    Eigen::Vector3d areaNormal(int v) const {
        Eigen::Vector3d n = Eigen::Vector3d::Zero();
        const Eigen::MatrixX3i& T = m_.rig.neutral.triangles;
        for (int f : vertexTriangles_[size_t(v)]) {
            const Eigen::Vector3d p0 = pos_.row(T(f, 0)), p1 = pos_.row(T(f, 1)), p2 = pos_.row(T(f, 2));
            n += (p1 - p0).cross(p2 - p0);
        }
        return n;
    }
    /// Vertex v's unit normal in the camera frame (the shading term's).
    Eigen::Vector3d cameraNormal(const State& s, int v) const { return (s.R * areaNormal(v)).normalized(); }

    int numParams() const { return K_ + E_ + 7; }
    /// The identity prior's std from now on (FaceFitOptions::identitySigma, or the per-image one).
    void setIdentitySigma(double sigma) { idSigma_ = sigma; }

    Eigen::Vector3d modelPoint(const State& s, int v) const {  // metres, head frame
        Eigen::Vector3d p = m_.rig.neutral.vertices.row(v).transpose();
        for (int k = 0; k < K_; ++k) p += s.c[k] * m_.identityModes[k].row(v).transpose();
        for (int i = 0; i < E_; ++i)
            if (s.w[i] != 0) p += s.w[i] * m_.rig.deltas[i].row(v).transpose();
        return mpu_ * p;
    }

    /// Residuals and (optionally) their Jacobian in the order [c, w, rotation increment, t, log f].
    void evaluate(const State& s, const Targets& tg, Eigen::VectorXd& r, Eigen::MatrixXd* J) const {
        const int P = numParams();
        const std::vector<Target>& lm = tg.points;
        const std::vector<DepthTarget>& depth = tg.depth;
        const int rows = 2 * int(lm.size()) + int(tg.lines.size()) + int(depth.size()) + int(tg.shade.size()) + K_ + E_ + 1;
        r.setZero(rows);
        if (J) J->setZero(rows, P);
        const double f = f0_ * std::exp(s.logFocal);
        int row = 0;
        auto basisJacobian = [&](int v, const Eigen::RowVector3d& dOut_dPc, int rr, double scale) {
            // d(out)/d(param) for the shape parameters: dOut/dPc * R * mpu * basis
            const Eigen::RowVector3d g = scale * dOut_dPc * s.R * mpu_;
            for (int k = 0; k < K_; ++k) (*J)(rr, k) = g.dot(m_.identityModes[k].row(v));
            for (int i = 0; i < E_; ++i) (*J)(rr, K_ + i) = g.dot(m_.rig.deltas[i].row(v));
        };
        for (const auto& tg : lm) {
            const Eigen::Vector3d pw = modelPoint(s, tg.vertex);
            const Eigen::Vector3d q = s.R * pw;
            const Eigen::Vector3d pc = q + s.t;
            const double z = std::max(pc.z(), 1e-4);
            const double u = f * pc.x() / z + k_.cx, v = f * pc.y() / z + k_.cy;
            r[row] = tg.weight * (u - tg.pixel.x());
            r[row + 1] = tg.weight * (v - tg.pixel.y());
            if (J) {
                const Eigen::RowVector3d du(f / z, 0, -f * pc.x() / (z * z)), dv(0, f / z, -f * pc.y() / (z * z));
                basisJacobian(tg.vertex, du, row, tg.weight);
                basisJacobian(tg.vertex, dv, row + 1, tg.weight);
                const Eigen::Matrix3d dq = -skew(q);  // d(R p)/d(rotation increment), left-multiplied
                J->block(row, K_ + E_, 1, 3) = tg.weight * du * dq;
                J->block(row + 1, K_ + E_, 1, 3) = tg.weight * dv * dq;
                J->block(row, K_ + E_ + 3, 1, 3) = tg.weight * du;
                J->block(row + 1, K_ + E_ + 3, 1, 3) = tg.weight * dv;
                (*J)(row, P - 1) = tg.weight * f * pc.x() / z;
                (*J)(row + 1, P - 1) = tg.weight * f * pc.y() / z;
            }
            row += 2;
        }
        for (const auto& ln : tg.lines) {
            const Eigen::Vector3d q = s.R * modelPoint(s, ln.vertex);
            const Eigen::Vector3d pc = q + s.t;
            const double z = std::max(pc.z(), 1e-4);
            const Eigen::Vector2d uv(f * pc.x() / z + k_.cx, f * pc.y() / z + k_.cy);
            r[row] = ln.weight * ln.normal.dot(uv - ln.pixel);
            if (J) {
                const double nx = ln.normal.x(), ny = ln.normal.y();
                const Eigen::RowVector3d dn(nx * f / z, ny * f / z, -f * (nx * pc.x() + ny * pc.y()) / (z * z));
                basisJacobian(ln.vertex, dn, row, ln.weight);
                J->block(row, K_ + E_, 1, 3) = ln.weight * dn * (-skew(q));
                J->block(row, K_ + E_ + 3, 1, 3) = ln.weight * dn;
                (*J)(row, P - 1) = ln.weight * f * (nx * pc.x() + ny * pc.y()) / z;
            }
            ++row;
        }
        if (!tg.shade.empty()) shadePositions(s, tg.shadeVertices);
        for (const auto& sh : tg.shade) {
            shadeRow(s, tg, sh, f, row, r, J);
            ++row;
        }
        for (const auto& d : depth) {
            const Eigen::Vector3d pw = modelPoint(s, d.vertex);
            const Eigen::Vector3d q = s.R * pw;
            r[row] = d.weight * d.normal.dot(q + s.t - d.point);
            if (J) {
                const Eigen::RowVector3d dn = d.normal.transpose();
                basisJacobian(d.vertex, dn, row, d.weight);
                J->block(row, K_ + E_, 1, 3) = d.weight * dn * (-skew(q));
                J->block(row, K_ + E_ + 3, 1, 3) = d.weight * dn;
            }
            ++row;
        }
        for (int k = 0; k < K_; ++k, ++row) {
            r[row] = s.c[k] / idSigma_;
            if (J) (*J)(row, k) = 1.0 / idSigma_;
        }
        for (int i = 0; i < E_; ++i, ++row) {
            r[row] = s.w[i] / o_.expressionSigma;
            if (J) (*J)(row, K_ + i) = 1.0 / o_.expressionSigma;
        }
        const double fs = o_.fitFocal ? o_.focalSigma : 1e-6;
        r[row] = s.logFocal / fs;
        if (J) (*J)(row, P - 1) = 1.0 / fs;
    }

    State step(const State& s, const Eigen::VectorXd& d) const {
        State n = s;
        n.c += d.head(K_);
        n.w += d.segment(K_, E_);
        for (int i = 0; i < E_; ++i) n.w[i] = std::clamp(n.w[i], 0.0, 1.0);
        n.R = expSo3(d.segment<3>(K_ + E_)) * s.R;
        n.t += d.segment<3>(K_ + E_ + 3);
        n.logFocal += d[numParams() - 1];
        return n;
    }

    /// The landmark noise as a multiple of its nominal sigma, from the landmarks' weighted
    /// residuals at s: kappa^2 = RSS / (n - gamma), gamma = trace(H^-1 H_lm) the degrees of
    /// freedom the fit spends on the landmark rows (H = J^T J of every row, priors included,
    /// over the free parameters: expression weights at a bound are held), n the rows' count
    /// (each landmark's two rows counted by its robust weight). Also returns gamma.
    double landmarkNoiseScale(const State& s, const Targets& tg, double n, double* gamma) const {
        Eigen::VectorXd r;
        Eigen::MatrixXd J;
        evaluate(s, tg, r, &J);
        std::vector<int> free;
        for (int p = 0; p < numParams(); ++p) {
            if (p >= K_ && p < K_ + E_ && (s.w[p - K_] <= 0.0 || s.w[p - K_] >= 1.0)) continue;
            if (p == numParams() - 1 && !o_.fitFocal) continue;
            free.push_back(p);
        }
        const Eigen::Index F = Eigen::Index(free.size());
        Eigen::MatrixXd Jf(J.rows(), F);
        for (Eigen::Index j = 0; j < F; ++j) Jf.col(j) = J.col(free[size_t(j)]);
        const int from = 0, to = 2 * int(tg.points.size());
        const Eigen::MatrixXd H = Jf.transpose() * Jf;
        const Eigen::MatrixXd Ji = Jf.middleRows(from, to - from);
        const Eigen::MatrixXd Hi = Ji.transpose() * Ji;  // the landmark rows' share of H
        const double g = H.ldlt().solve(Hi).trace();
        if (gamma) *gamma = g;
        const double rss = r.segment(from, to - from).squaredNorm();
        return std::sqrt(rss / std::max(1.0, n - g));
    }

    /// Projected Levenberg-Marquardt: expression weights at a bound whose gradient pushes
    /// outward are held for the step.
    int solve(State& s, const Targets& tg, int iterations, bool rigidOnly) const {
        const int P = numParams();
        Eigen::VectorXd r, rn;
        Eigen::MatrixXd J;
        double lambda = 1e-3;
        evaluate(s, tg, r, &J);
        double cost = r.squaredNorm();
        int steps = 0;
        for (int it = 0; it < iterations; ++it) {
            const Eigen::VectorXd g = J.transpose() * r;
            Eigen::MatrixXd H = J.transpose() * J;
            std::vector<bool> held(P, false);
            for (int k = 0; k < K_ + E_; ++k) held[k] = rigidOnly;
            for (int i = 0; i < E_ && !rigidOnly; ++i) {
                const double w = s.w[i];
                if ((w <= 0.0 && g[K_ + i] > 0) || (w >= 1.0 && g[K_ + i] < 0)) held[K_ + i] = true;
            }
            if (!o_.fitFocal) held[P - 1] = true;
            bool accepted = false;
            for (int tries = 0; tries < 8 && !accepted; ++tries) {
                Eigen::MatrixXd A = H;
                for (int p = 0; p < P; ++p) {
                    A(p, p) += lambda * std::max(H(p, p), 1e-9);
                    if (held[p]) {
                        A.row(p).setZero();
                        A.col(p).setZero();
                        A(p, p) = 1.0;
                    }
                }
                Eigen::VectorXd b = -g;
                for (int p = 0; p < P; ++p)
                    if (held[p]) b[p] = 0;
                const Eigen::VectorXd d = A.ldlt().solve(b);
                if (!d.allFinite()) {
                    lambda *= 10;
                    continue;
                }
                State n = step(s, d);
                evaluate(n, tg, rn, nullptr);
                const double nc = rn.squaredNorm();
                if (nc < cost) {
                    s = n;
                    cost = nc;
                    lambda = std::max(1e-7, lambda * 0.3);
                    accepted = true;
                    ++steps;
                } else {
                    lambda *= 10;
                }
            }
            if (!accepted) break;
            const double before = r.squaredNorm();
            evaluate(s, tg, r, &J);
            if (before - cost < 1e-9 * before) break;
        }
        return steps;
    }

private:
    /// r = w (I(project(v)) - light . Y(n_v)): the photo's intensity under the vertex against
    /// the light's prediction from its normal; the Jacobian through both the projection (the
    /// image gradient) and the normal (its one-ring of triangles).
    void shadeRow(const State& s, const Targets& tg, const ShadeTarget& sh, double f, int row, Eigen::VectorXd& r,
                  Eigen::MatrixXd* J) const {
        const int v = sh.vertex, P = numParams();
        const Eigen::Vector3d q = s.R * pos_.row(v).transpose();
        const Eigen::Vector3d pc = q + s.t;
        const double z = std::max(pc.z(), 1e-4);
        double I = 0;
        Eigen::Vector2d g;
        if (!tg.image->sample(f * pc.x() / z + k_.cx, f * pc.y() / z + k_.cy, I, g)) return;  // off the photo: no residual
        const Eigen::Vector3d m = areaNormal(v);
        const double mn = m.norm();
        if (!(mn > 0)) return;
        const Eigen::Vector3d nm = m / mn, nc = s.R * nm;
        Eigen::Matrix<double, 9, 3> dY;
        const Eigen::Matrix<double, 9, 1> Y = detail::shBasis(nc, &dY);
        r[row] = sh.weight * (I - sh.albedo * tg.light.dot(Y));
        if (!J) return;
        const double w = sh.weight;
        // through the projection
        const Eigen::RowVector3d dn(g.x() * f / z, g.y() * f / z, -f * (g.x() * pc.x() + g.y() * pc.y()) / (z * z));
        const Eigen::Vector3d gp = (w * dn * s.R * mpu_).transpose();
        Eigen::VectorXd dShape = basis_.middleCols<3>(3 * Eigen::Index(v)) * gp;
        const Eigen::Vector3d gn = sh.albedo * (dY.transpose() * tg.light);  // d(prediction)/d(n_camera)
        J->block(row, K_ + E_, 1, 3) = w * dn * (-skew(q)) + w * gn.transpose() * skew(nc);
        J->block(row, K_ + E_ + 3, 1, 3) = w * dn;
        (*J)(row, P - 1) = w * f * (g.x() * pc.x() + g.y() * pc.y()) / z;
        // through the normal: dr/dm = -w gn^T R (I - nm nm^T) / |m|, m = sum over the one-ring of (p1 - p0) x (p2 - p0)
        const Eigen::Vector3d a = -w * ((Eigen::Matrix3d::Identity() - nm * nm.transpose()) * (s.R.transpose() * gn)) / mn;
        const Eigen::MatrixX3i& T = m_.rig.neutral.triangles;
        // each ring vertex's coefficient first (a vertex is in several of the ring's triangles)
        std::vector<std::pair<int, Eigen::Vector3d>> ring;
        auto add = [&](int vertex, const Eigen::Vector3d& c) {
            for (auto& e : ring)
                if (e.first == vertex) {
                    e.second += c;
                    return;
                }
            ring.emplace_back(vertex, c);
        };
        for (int t : vertexTriangles_[size_t(v)]) {
            const int i0 = T(t, 0), i1 = T(t, 1), i2 = T(t, 2);
            const Eigen::Vector3d p0 = pos_.row(i0), e1 = pos_.row(i1).transpose() - p0, e2 = pos_.row(i2).transpose() - p0;
            const Eigen::Vector3d c1 = mpu_ * e2.cross(a), c2 = mpu_ * a.cross(e1);
            add(i0, -(c1 + c2));
            add(i1, c1);
            add(i2, c2);
        }
        for (const auto& [vertex, c] : ring) dShape += basis_.middleCols<3>(3 * Eigen::Index(vertex)) * c;
        J->row(row).head(K_ + E_) = dShape.transpose();
    }

    const FaceModel& m_;
    int K_, E_;
    Intrinsics k_;
    double mpu_, f0_;
    const FaceFitOptions& o_;
    double idSigma_;  // the identity prior's std (identitySigma or identityFromNoise's)
    std::vector<std::vector<int>> vertexTriangles_;  // with the shading term
    mutable Eigen::MatrixX3d pos_;  // shadePositions(): the current head-frame positions (metres) of the vertices it was given
    Eigen::MatrixXd basis_;  // (K + E) x 3V: column 3v + d = every shape coefficient's effect on coordinate d of v
};

double rms(const std::vector<Eigen::Vector2d>& a, const std::vector<cv::Point2f>& b, int from, int to) {
    double s = 0;
    for (int i = from; i < to; ++i) s += (a[i] - Eigen::Vector2d(b[i].x, b[i].y)).squaredNorm();
    return std::sqrt(s / std::max(1, to - from));
}

}  // namespace

std::vector<double> mirrorSpreadWeights(const std::vector<float>& spread, double sigmaPx, MirrorSpreadWeighting how) {
    if (spread.size() != size_t(kNumFaceLandmarks) ||
        !std::all_of(spread.begin(), spread.end(), [](float d) { return std::isfinite(d) && d >= 0; }))
        throw InvalidInputError("mirrorSpreadWeights: need 68 finite spreads >= 0, got " + std::to_string(spread.size()));
    if (!(sigmaPx > 0)) throw InvalidInputError("mirrorSpreadWeights: sigmaPx must be > 0");
    std::vector<double> w(spread.size(), 1.0);
    if (how == MirrorSpreadWeighting::Off || how == MirrorSpreadWeighting::PerImageAllTerms) return w;
    double meanSq = 0;
    for (float d : spread) meanSq += double(d) * d / double(spread.size());
    const double s2 = sigmaPx * sigmaPx;
    for (size_t i = 0; i < w.size(); ++i) {
        const double d2 = how == MirrorSpreadWeighting::PerImage ? meanSq : double(spread[i]) * spread[i];
        w[i] = sigmaPx / std::sqrt(s2 + d2 / 8.0);
    }
    return w;
}

std::vector<double> robustLandmarkWeights(const std::vector<Eigen::Vector2d>& projected,
                                          const std::vector<cv::Point2f>& points, double sigmaPx, double c) {
    if (projected.size() != size_t(kNumFaceLandmarks) || points.size() != size_t(kNumFaceLandmarks))
        throw InvalidInputError("robustLandmarkWeights: need 68 projected and 68 detected points");
    if (!(c > 0) || !(sigmaPx > 0))
        throw InvalidInputError("robustLandmarkWeights: the constant and the noise must be > 0");
    std::vector<double> r(static_cast<size_t>(kNumFaceLandmarks));
    for (size_t i = 0; i < r.size(); ++i) r[i] = (projected[i] - Eigen::Vector2d(points[i].x, points[i].y)).norm();
    std::vector<double> inner(r.begin() + 17, r.end());
    std::nth_element(inner.begin(), inner.begin() + std::ptrdiff_t(inner.size() / 2), inner.end());
    const double scale = std::max(sigmaPx, inner[inner.size() / 2] / 1.1774);
    std::vector<double> w(r.size(), 1.0);
    for (size_t i = 17; i < r.size(); ++i) w[i] = 1.0 / (1.0 + std::pow(r[i] / (c * scale), 2));
    return w;
}

std::string FaceFit::report() const {
    std::ostringstream s;
    s.precision(3);
    s << "face fit: landmark RMS " << rmsPx << " px (inner " << rmsInnerPx << ", mean face rigid " << initialRmsPx
      << "), focal " << camera.intrinsics.fx << " px, distance " << camera.worldToCamera.translation().norm()
      << " m, |identity| " << identity.norm();
    if (landmarkNoisePx > 0)
        s << " (prior std " << identitySigma << " from the landmarks' noise " << landmarkNoisePx << " px)";
    std::vector<std::pair<double, int>> top;
    for (int i = 0; i < expression.size(); ++i)
        if (expression[i] > 0.05) top.emplace_back(expression[i], i);
    std::sort(top.rbegin(), top.rend());
    s << ", " << top.size() << " expression(s) > 0.05";
    for (size_t i = 0; i < std::min<size_t>(3, top.size()); ++i)
        s << (i ? ", " : " (") << person.names[top[i].second] << " " << top[i].first << (i + 1 == std::min<size_t>(3, top.size()) ? ")" : "");
    s << ", " << iterations << " steps, " << seconds << " s";
    return s.str();
}

FaceFit fitFaceModel(const FaceModel& model, const FaceLandmarks& lm, cv::Size size, const FaceFitOptions& o) {
    const auto t0 = Clock::now();
    if (!lm.found()) throw InvalidInputError("fitFaceModel: no 68 landmarks (" + lm.reason + ")");
    if (int(model.rig.landmarkVertices.size()) != kNumFaceLandmarks)
        throw InvalidInputError("fitFaceModel: " + model.name + " has no 68 landmark vertices");
    if (size.width <= 0 || size.height <= 0) throw InvalidInputError("fitFaceModel: empty image size");
    if (!(o.landmarkSigma > 0) || !(o.identitySigma > 0) || !(o.expressionSigma > 0) || !(o.focalSigma > 0) ||
        o.outerIterations < 1 || o.innerIterations < 1 || !(o.jawWeight >= 0) || !(o.browWeight >= 0) ||
        !(o.landmarkRobust >= 0) || o.robustRounds < 0 || !(o.identityModelSigma > 0))
        throw InvalidInputError(
            "fitFaceModel: sigmas must be > 0, iterations >= 1, jawWeight, browWeight, "
            "landmarkRobust and robustRounds >= 0");
    if (!o.landmarkWeights.empty() &&
        (o.landmarkWeights.size() != size_t(kNumFaceLandmarks) ||
         !std::all_of(o.landmarkWeights.begin(), o.landmarkWeights.end(), [](double w) { return w >= 0 && std::isfinite(w); })))
        throw InvalidInputError("fitFaceModel: landmarkWeights must be empty or 68 finite weights >= 0");
    if (!o.depth.empty() && (o.depth.type() != CV_32F || o.depth.size() != size))
        throw InvalidInputError("fitFaceModel: depth must be CV_32F metres of the image's size");
    if (!o.image.empty() && ((o.image.type() != CV_8UC3 && o.image.type() != CV_8UC1) || o.image.size() != size))
        throw InvalidInputError("fitFaceModel: image must be 8-bit BGR or grey of the image's size");
    if (!(o.outlineWeight >= 0) || !(o.outlineSearch > 0) || !(o.outlineSmooth >= 0) || !(o.outlineTrim >= 0) ||
        !(o.shadingWeight >= 0) || !(o.shadingSmooth >= 0) || o.shadingSamples < 1 || !(o.shadingAlbedoSmooth >= 0) ||
        !(o.shadingHighlightTrim >= 0) || o.shadingChannel < -1 || o.shadingChannel > 2)
        throw InvalidInputError(
            "fitFaceModel: outline and shading weights, smoothing and trim must be >= 0, "
            "outlineSearch > 0, shadingSamples >= 1, shadingChannel -1..2");
    const double mpu = millimetresPerUnit(model.rig.neutral.units) / 1000.0;
    const int K = o.identityModes < 0 ? model.numIdentityModes() : std::min(o.identityModes, model.numIdentityModes());
    const int E = o.fitExpressions ? model.rig.numShapes() : 0;

    Intrinsics k;
    k.width = size.width;
    k.height = size.height;
    const double f0 = o.focalPx > 0 ? o.focalPx : 1.2 * std::max(size.width, size.height);
    k.cx = (size.width - 1) * 0.5;
    k.cy = (size.height - 1) * 0.5;
    Problem problem(model, K, k, mpu, f0, o);

    const std::vector<int>& base =
        model.detectorLandmarkVertices.size() == 68 ? model.detectorLandmarkVertices : model.rig.landmarkVertices;
    // start: the mean face's pose by PnP from a frontal guess (model y up, face toward +z)
    State s;
    s.c = Eigen::VectorXd::Zero(K);
    s.w = Eigen::VectorXd::Zero(E);
    {
        std::vector<cv::Point3d> obj;
        std::vector<cv::Point2d> img;
        Eigen::Vector3d centre = Eigen::Vector3d::Zero();
        double halfWidth = 0;
        for (int i = 0; i < kNumFaceLandmarks; ++i) {
            const Eigen::Vector3d p = mpu * model.rig.neutral.vertices.row(base[size_t(i)]).transpose();
            obj.emplace_back(p.x(), p.y(), p.z());
            img.emplace_back(lm.points[i].x, lm.points[i].y);
            centre += p / kNumFaceLandmarks;
        }
        for (int i = 0; i < 17; ++i) halfWidth = std::max(halfWidth, std::abs(obj[i].x - centre.x()));
        const Eigen::Matrix3d R0 = Eigen::Vector3d(1, -1, -1).asDiagonal();
        const double depth = f0 * 2 * halfWidth / std::max(1.0, lm.faceWidth());
        const Eigen::Vector3d c2 = Eigen::Vector2d(lm.faceBox.x + lm.faceBox.width / 2, lm.faceBox.y + lm.faceBox.height / 2)
                                       .homogeneous();
        Eigen::Vector3d t = Eigen::Vector3d((c2.x() - k.cx) * depth / f0, (c2.y() - k.cy) * depth / f0, depth) - R0 * centre;
        cv::Mat rvec, tvec = (cv::Mat_<double>(3, 1) << t.x(), t.y(), t.z());
        cv::Rodrigues(cv::Matx33d(1, 0, 0, 0, -1, 0, 0, 0, -1), rvec);
        const cv::Matx33d Kcv(f0, 0, k.cx, 0, f0, k.cy, 0, 0, 1);
        if (!cv::solvePnP(obj, img, Kcv, cv::noArray(), rvec, tvec, true, cv::SOLVEPNP_ITERATIVE))
            throw SolverError("fitFaceModel: the start pose (solvePnP) failed");
        cv::Matx33d Rcv;
        cv::Rodrigues(rvec, Rcv);
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 3; ++c) s.R(r, c) = Rcv(r, c);
        s.t = Eigen::Vector3d(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
        if (!(s.t.z() > 0)) throw SolverError("fitFaceModel: the start pose puts the face behind the camera");
    }

    const bool haveSpread = lm.mirrorSpread.size() == size_t(kNumFaceLandmarks);
    const double sigmaPx = [&] {
        const double s = std::max(0.5, o.landmarkSigma * std::max(1.0, lm.faceWidth()));
        if (!haveSpread || o.mirrorSpreadWeighting != MirrorSpreadWeighting::PerImageAllTerms) return s;
        return s / mirrorSpreadWeights(lm.mirrorSpread, s, MirrorSpreadWeighting::PerImage)[0];
    }();
    std::vector<int> vertices = base;
    std::vector<double> robust(size_t(kNumFaceLandmarks), 1.0);  // IRLS weights (landmarkRobust)
    const std::vector<double> spreadW =  // mirrorSpreadWeighting (all 1 without a spread)
        haveSpread
            ? mirrorSpreadWeights(lm.mirrorSpread, sigmaPx, o.mirrorSpreadWeighting)
            : std::vector<double>(size_t(kNumFaceLandmarks), 1.0);
    auto targets = [&](const std::vector<int>& vs) {
        std::vector<Target> t;
        for (int i = 0; i < kNumFaceLandmarks; ++i)
            t.push_back({vs[i], Eigen::Vector2d(lm.points[i].x, lm.points[i].y),
                         (i < 17   ? o.jawWeight
                          : i < 27 ? o.browWeight
                                   : 1.0) *
                             (o.landmarkWeights.empty() ? 1.0 : o.landmarkWeights[size_t(i)]) * spreadW[size_t(i)] *
                             std::sqrt(robust[size_t(i)]) / sigmaPx});
        return t;
    };
    auto project = [&](const State& st, const std::vector<int>& vs) {
        const double f = f0 * std::exp(st.logFocal);
        std::vector<Eigen::Vector2d> px;
        for (int v : vs) {
            const Eigen::Vector3d pc = st.R * problem.modelPoint(st, v) + st.t;
            px.emplace_back(f * pc.x() / pc.z() + k.cx, f * pc.y() / pc.z() + k.cy);
        }
        return px;
    };
    FaceFit fit;
    fit.identitySigma = o.identitySigma;
    // rigid pose of the mean face first (the camera-fit baseline), then everything
    Targets rigidTargets;
    rigidTargets.points = targets(vertices);
    fit.iterations += problem.solve(s, rigidTargets, o.innerIterations, true);
    fit.initialRmsPx = rms(project(s, vertices), lm.points, 0, kNumFaceLandmarks);

    const detail::JawSilhouette jaw(model.rig.neutral, model.rig.landmarkVertices);
    std::unique_ptr<detail::OutlineEdges> outline;
    const double facePx = std::max(1.0, lm.faceWidth());
    if (!o.image.empty() && o.outlineWeight > 0)
        outline = std::make_unique<detail::OutlineEdges>(o.image, model.rig.neutral, detail::outlineRegion(model, o.outlineRegion),
                                                          o.outlineSmooth * facePx, lm.faceBox, 0.5, o.outlineColour);
    std::vector<DepthTarget> depthTargets;
    std::vector<LineTarget> lineTargets;
    // the photo's shading: skin the landmarks enclose, the light fitted to it each round
    std::unique_ptr<detail::ShadingImage> shading;
    cv::Mat skin;
    std::vector<bool> shadeRegion;
    std::vector<ShadeTarget> shadeTargets;
    std::vector<int> shadeVertices;
    Eigen::Matrix<double, 9, 1> light = Eigen::Matrix<double, 9, 1>::Zero();
    if (!o.image.empty() && o.shadingWeight > 0) {
        const cv::Rect box = cv::boundingRect(lm.points);
        const int margin = int(std::ceil(0.25 * facePx));
        shading = std::make_unique<detail::ShadingImage>(
            o.image, o.shadingSmooth * facePx,
            cv::Rect(box.x - margin, box.y - margin, box.width + 2 * margin, box.height + 2 * margin),
            o.shadingChannel);
        skin = detail::skinMask(lm.points, size, o.shadingNeck);
        shadeRegion = detail::outlineRegion(model, o.shadingNeck > 0 ? OutlineRegion::FaceAndNeck : OutlineRegion::Face);
    }
    const int rounds = o.outerIterations + (o.landmarkRobust > 0 ? o.robustRounds : 0);
    for (int outer = 0; outer < rounds; ++outer) {
        if (o.landmarkRobust > 0 && outer > 0)
            robust = robustLandmarkWeights(project(s, vertices), lm.points, sigmaPx, o.landmarkRobust);
        const double f = f0 * std::exp(s.logFocal);
        Intrinsics kf = k;
        kf.fx = kf.fy = f;
        // the current shape (model units) and its vertices in the camera frame (metres)
        const Eigen::MatrixX3d V = model.shape(s.c, s.w);
        Eigen::MatrixX3d camV(model.numVertices(), 3);
        for (int v = 0; v < model.numVertices(); ++v) camV.row(v) = (s.R * (mpu * V.row(v).transpose()) + s.t).transpose();
        if (outline) {
            lineTargets.clear();
            // robust: an edge much farther than the typical one (hair, a collar, the background's
            // own edges) is dropped, the others Huber-weighted by their current distance
            const auto matches = outline->match(camV, kf, o.outlineSearch * facePx);
            std::vector<double> dist;
            for (const auto& m : matches) {
                const Eigen::Vector3d pc = camV.row(m.vertex).transpose();
                dist.push_back(std::abs(m.normal.dot(Eigen::Vector2d(f * pc.x() / pc.z() + k.cx, f * pc.y() / pc.z() + k.cy) - m.edge)));
            }
            double scale = sigmaPx;
            if (!dist.empty()) {
                std::vector<double> d = dist;
                std::nth_element(d.begin(), d.begin() + std::ptrdiff_t(d.size() / 2), d.end());
                scale = std::max(scale, 1.4826 * d[d.size() / 2]);
            }
            const double keep = o.outlineTrim * scale, huber = sigmaPx;
            std::vector<double> hw;
            for (size_t i = 0; i < matches.size(); ++i) {
                if (o.outlineTrim > 0 && dist[i] > keep) continue;
                lineTargets.push_back({matches[i].vertex, matches[i].edge, matches[i].normal, 0.0});
                hw.push_back(dist[i] > huber ? std::sqrt(huber / dist[i]) : 1.0);
            }
            const double w = lineTargets.empty() ? 0.0
                                                 : std::sqrt(o.outlineWeight * 2.0 * kNumFaceLandmarks /
                                                             double(lineTargets.size())) / sigmaPx;
            for (size_t i = 0; i < lineTargets.size(); ++i) lineTargets[i].weight = w * hw[i];
        }
        if (shading) {
            const Eigen::MatrixX3d N = computeVertexNormals(V, model.rig.neutral.triangles);
            const std::vector<bool> visible = detail::visibleVertices(camV, model.rig.neutral.triangles, kf);
            std::vector<int> cand;
            for (int v = 0; v < model.numVertices(); ++v) {
                if (!shadeRegion[size_t(v)] || !visible[size_t(v)]) continue;
                const Eigen::Vector3d pc = camV.row(v).transpose(), nc = s.R * N.row(v).transpose();
                if (-nc.dot(pc) < 0.35 * pc.norm() * nc.norm()) continue;  // grazing or facing away
                const int x = int(std::lround(f * pc.x() / pc.z() + k.cx)), y = int(std::lround(f * pc.y() / pc.z() + k.cy));
                if (x < 0 || y < 0 || x >= size.width || y >= size.height || !skin.at<uchar>(y, x)) continue;
                cand.push_back(v);
            }
            shadeTargets.clear();
            std::vector<double> I;
            std::vector<int> chosen;
            const size_t stride = std::max<size_t>(1, cand.size() / size_t(std::max(1, o.shadingSamples)));
            for (size_t i = 0; i < cand.size(); i += stride) {
                const Eigen::Vector3d pc = camV.row(cand[i]).transpose();
                double value;
                Eigen::Vector2d g;
                if (!shading->sample(f * pc.x() / pc.z() + k.cx, f * pc.y() / pc.z() + k.cy, value, g)) continue;
                shadeTargets.push_back({cand[i], 0.0});
                I.push_back(value);
                chosen.push_back(cand[i]);
            }
            shadeVertices = problem.ringVertices(chosen);
            problem.shadePositions(s, shadeVertices);
            std::vector<Eigen::Vector3d> normals;
            for (int v : chosen) normals.push_back(problem.cameraNormal(s, v));
            double scale = 1;
            light = detail::fitLight(I, normals, scale);
            std::vector<double> albedo(I.size(), 1.0);
            if (o.shadingAlbedoSmooth > 0 && I.size() >= 9) {
                // a smooth albedo map (moles, a beard, make-up): the local ratio of the photo to the
                // light's prediction, a Gaussian in the image over the samples; the light refitted to
                // the photo divided by it; only the shading's finer detail is left to the shape
                std::vector<Eigen::Vector2d> at;
                for (int v : chosen) {
                    const Eigen::Vector3d pc = camV.row(v).transpose();
                    at.emplace_back(f * pc.x() / pc.z(), f * pc.y() / pc.z());
                }
                const double inv = 1.0 / (2.0 * std::pow(o.shadingAlbedoSmooth * facePx, 2));
                for (int round = 0; round < 2; ++round) {
                    std::vector<double> S(I.size());
                    for (size_t i = 0; i < I.size(); ++i) S[i] = light.dot(detail::shBasis(normals[i]));
                    for (size_t i = 0; i < I.size(); ++i) {
                        double num = 0, den = 0;
                        for (size_t j = 0; j < I.size(); ++j) {
                            const double g = std::exp(-(at[i] - at[j]).squaredNorm() * inv);
                            num += g * I[j] * S[j];
                            den += g * S[j] * S[j];
                        }
                        albedo[i] = den > 1e-12 ? std::clamp(num / den, 0.2, 5.0) : 1.0;
                    }
                    std::vector<double> J(I.size());
                    for (size_t i = 0; i < I.size(); ++i) J[i] = I[i] / albedo[i];
                    light = detail::fitLight(J, normals, scale);
                }
            }
            const double w = shadeTargets.size() < 9 ? 0.0
                                                     : std::sqrt(o.shadingWeight * 2.0 * kNumFaceLandmarks /
                                                                 double(shadeTargets.size())) / scale;
            for (size_t i = 0; i < shadeTargets.size(); ++i) {  // Huber beyond 1.5 robust sigmas (albedo, highlights)
                shadeTargets[i].albedo = albedo[i];
                const double signedRes = I[i] / albedo[i] - light.dot(detail::shBasis(normals[i]));
                const double res = std::abs(signedRes);
                shadeTargets[i].weight = w * (res > 1.5 * scale ? std::sqrt(1.5 * scale / res) : 1.0);
                // a specular highlight: far brighter than any diffuse prediction, left out
                if (o.shadingHighlightTrim > 0 && signedRes > o.shadingHighlightTrim * scale) shadeTargets[i].weight = 0;
            }
            if (w == 0) shadeTargets.clear();
        }
        if (o.contour) {
            vertices = jaw.match(camV, kf, lm.points, base);
        }
        if (!o.depth.empty()) {
            depthTargets.clear();
            const Eigen::MatrixX3d N = computeVertexNormals(V, model.rig.neutral.triangles);
            const int stride = std::max(1, model.numVertices() / 1500);
            for (int v = 0; v < model.numVertices(); v += stride) {
                const Eigen::Vector3d pc = s.R * (mpu * V.row(v).transpose()) + s.t;
                const Eigen::Vector3d nc = s.R * N.row(v).transpose();
                if (nc.dot(pc) >= -0.3 * pc.norm()) continue;  // facing away or grazing
                const int x = int(std::lround(f * pc.x() / pc.z() + k.cx)), y = int(std::lround(f * pc.y() / pc.z() + k.cy));
                if (x < 0 || y < 0 || x >= size.width || y >= size.height) continue;
                const float z = o.depth.at<float>(y, x);
                if (!(z > 0) || std::abs(z - pc.z()) > 0.02) continue;  // off the face or another surface
                // the depth point on the ray through the pixel (the photo's camera is the fitted one)
                const Eigen::Vector3d ray((x - k.cx) / f, (y - k.cy) / f, 1.0);
                depthTargets.push_back(DepthTarget{v, Eigen::Vector3d(double(z) * ray), Eigen::Vector3d(nc.normalized()), 0.0});
            }
            const double w = depthTargets.empty() ? 0.0
                                                  : std::sqrt(o.depthWeight * 2.0 * kNumFaceLandmarks /
                                                              double(depthTargets.size())) / (o.depthSigmaMm / 1000.0);
            for (auto& d : depthTargets) d.weight = w;
        }
        Targets all;
        all.points = targets(vertices);
        all.lines = lineTargets;
        all.depth = depthTargets;
        all.shade = shadeTargets;
        all.shadeVertices = shadeVertices;
        all.image = shading.get();
        all.light = light;
        fit.iterations += problem.solve(s, all, o.innerIterations, false);
        if (o.identityFromNoise && outer + 1 < rounds) {
            // the landmarks' own noise after this solve: the data weighed against the model's prior
            double n = 0, gamma = 0;
            for (int i = 0; i < kNumFaceLandmarks; ++i) n += 2 * robust[size_t(i)];
            const double kappa = problem.landmarkNoiseScale(s, all, n, &gamma);
            fit.landmarkNoisePx = kappa * sigmaPx;
            fit.landmarkDof = gamma;
            fit.identitySigma = o.identityModelSigma / std::max(kappa, 1e-3);
            problem.setIdentitySigma(fit.identitySigma);
        }
    }

    const auto px = project(s, vertices);
    fit.rmsPx = rms(px, lm.points, 0, kNumFaceLandmarks);
    fit.rmsInnerPx = rms(px, lm.points, 17, kNumFaceLandmarks);
    fit.identity = s.c;
    fit.expression = Eigen::VectorXd::Zero(model.rig.numShapes());
    fit.expression.head(E) = s.w;
    fit.camera.intrinsics = k;
    fit.camera.intrinsics.fx = fit.camera.intrinsics.fy = f0 * std::exp(s.logFocal);
    fit.camera.worldToCamera = Pose::Identity();
    fit.camera.worldToCamera.linear() = s.R;
    fit.camera.worldToCamera.translation() = s.t;
    fit.person = model.person(s.c);
    fit.mesh = fit.person.neutral;
    fit.mesh.vertices = model.shape(s.c, fit.expression);
    updateNormals(fit.mesh);
    fit.landmarkVertices = vertices;
    fit.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    return fit;
}

double alignedMeanVertexError(const Eigen::MatrixX3d& a, const Eigen::MatrixX3d& b, const std::vector<int>& vs) {
    if (a.rows() != b.rows() || a.rows() == 0) throw InvalidInputError("alignedMeanVertexError: vertex counts differ");
    std::vector<int> idx = vs;
    if (idx.empty())
        for (int i = 0; i < a.rows(); ++i) idx.push_back(i);
    Eigen::Matrix3Xd A(3, idx.size()), B(3, idx.size());
    for (size_t i = 0; i < idx.size(); ++i) {
        if (idx[i] < 0 || idx[i] >= a.rows()) throw InvalidInputError("alignedMeanVertexError: vertex out of range");
        A.col(Eigen::Index(i)) = a.row(idx[i]).transpose();
        B.col(Eigen::Index(i)) = b.row(idx[i]).transpose();
    }
    const Eigen::Matrix4d T = Eigen::umeyama(A, B, true);
    double sum = 0;
    for (Eigen::Index i = 0; i < A.cols(); ++i)
        sum += ((T.topLeftCorner<3, 3>() * A.col(i) + T.topRightCorner<3, 1>()) - B.col(i)).norm();
    return sum / double(A.cols());
}

}  // namespace wrinkle
