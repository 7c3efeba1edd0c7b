// Fixed-lag smoothing of the tracker's output (track/fixed_lag.hpp).
#include "wrinkle/track/fixed_lag.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "tracker_impl.hpp"
#include "wrinkle/error.hpp"

namespace wrinkle {

FixedLagSmoother::FixedLagSmoother(const FixedLagOptions& options, const Rig* rig) : opt_(options) {
    if (opt_.lagFrames < 0)
        throw InvalidInputError("fixed-lag smoother: lagFrames must be >= 0, got " + std::to_string(opt_.lagFrames));
    if (!(opt_.weightSigma >= 0)) throw InvalidInputError("fixed-lag smoother: weightSigma must be >= 0");
    if (rig) {
        rig->validate("fixed-lag smoother rig");
        const int V = rig->numVertices(), n = rig->numShapes();
        deltas_.resize(3 * V, n);
        neutral_.resize(3 * V);
        for (int v = 0; v < V; ++v)
            for (int c = 0; c < 3; ++c) neutral_[3 * v + c] = static_cast<float>(rig->neutral.vertices(v, c));
        for (int i = 0; i < n; ++i)
            for (int v = 0; v < V; ++v)
                for (int c = 0; c < 3; ++c) deltas_(3 * v + c, i) = static_cast<float>(rig->deltas[static_cast<std::size_t>(i)](v, c));
        runs_ = std::make_shared<track_detail::ColumnRuns>();
        runs_->build(deltas_);
        haveRig_ = true;
    }
}

void FixedLagSmoother::reset() {
    window_.clear();
    centre_ = 0;
}

TrackResult FixedLagSmoother::publish(std::size_t c) {
    const std::size_t lag = static_cast<std::size_t>(opt_.lagFrames);
    TrackResult& centre = window_[c];
    // With the rig the neighbours lend only their weights: the centre's vertices move out.
    TrackResult out;
    if (haveRig_) {
        Eigen::MatrixX3d v = std::move(centre.vertices);
        out = centre;
        out.vertices = std::move(v);
        centre.vertices.resize(0, 3);
    } else {
        out = centre;
    }
    const Eigen::Index n = out.weights.size();
    if (lag > 0 && out.tracked) {
        const std::size_t lo = c >= lag ? c - lag : 0, hi = std::min(window_.size() - 1, c + lag);
        const bool meanVertices = !haveRig_ && out.vertices.rows() > 0;  // a box without the rig
        std::vector<const TrackResult*> use;
        for (std::size_t j = lo; j <= hi; ++j) {
            const TrackResult& r = j == c ? out : window_[j];
            if (!r.tracked || r.weights.size() != n) continue;
            if (meanVertices && r.vertices.rows() != out.vertices.rows()) continue;
            use.push_back(&r);
        }
        Eigen::VectorXd a = out.weights;
        if (!(opt_.weightSigma > 0)) {  // a box
            a.setZero();
            for (const TrackResult* r : use) a += r->weights;
            a /= static_cast<double>(use.size());
            if (meanVertices && opt_.weightSigma == 0) {  // E is linear in the weights: the mean vertices
                Eigen::MatrixX3d vsum = Eigen::MatrixX3d::Zero(out.vertices.rows(), 3);
                for (const TrackResult* r : use) vsum += r->vertices;
                out.vertices = vsum / static_cast<double>(use.size());
            }
        } else {
            const double k = -0.5 / (opt_.weightSigma * opt_.weightSigma);
            for (Eigen::Index i = 0; i < n; ++i) {
                double sw = 0, s = 0;
                for (const TrackResult* r : use) {
                    const double d = r->weights[i] - out.weights[i], w = std::exp(k * d * d);
                    sw += w, s += w * r->weights[i];
                }
                if (sw > 0) a[i] = s / sw;
            }
        }
        out.weights = a;
    }
    if (haveRig_ && n == deltas_.cols()) {  // E = N + sum a_i B_i over the shapes' nonzero stretches
        Eigen::VectorXf e = neutral_;
        for (Eigen::Index i = 0; i < n; ++i)
            if (out.weights[i] != 0.0) runs_->axpy(static_cast<int>(i), static_cast<float>(out.weights[i]), deltas_, e);
        out.vertices = Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor>>(e.data(), e.size() / 3, 3)
                           .cast<double>();
    }
    return out;
}

bool FixedLagSmoother::push(TrackResult r, TrackResult& out) {
    window_.push_back(std::move(r));
    const std::size_t lag = static_cast<std::size_t>(opt_.lagFrames);
    // The frame to publish needs lag frames after it.
    if (window_.size() < centre_ + lag + 1) return false;
    out = publish(centre_);
    // Keep lag frames before the next centre.
    ++centre_;
    while (centre_ > lag) window_.pop_front(), --centre_;
    return true;
}

bool FixedLagSmoother::flush(TrackResult& out) {
    if (centre_ >= window_.size()) return false;
    out = publish(centre_);
    ++centre_;
    return true;
}

}  // namespace wrinkle
