// Eq. 3 on wrinkle maps: D(t) = sum_i alpha_i(t) M_i D_i over sparse tiles.
#include "wrinkle/wrinklemap/wrinkle_blend.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "geometry/detail_parallel.hpp"
#include "wrinkle/error.hpp"

namespace wrinkle {

namespace {

void checkMaps(const std::vector<WrinkleMap>& maps, const char* what) {
    if (maps.empty()) throw InvalidInputError(std::string(what) + ": no wrinkle maps");
    for (const auto& m : maps) {
        m.validate(what);
        if (m.displacementMm.size() != maps[0].displacementMm.size())
            throw InvalidInputError(std::string(what) + ": wrinkle map '" + m.name + "' is " + std::to_string(m.width()) +
                                    "x" + std::to_string(m.height()) + ", '" + maps[0].name + "' is " +
                                    std::to_string(maps[0].width()) + "x" + std::to_string(maps[0].height()));
    }
}

// One tile row: o = a * d, o += a * d (64 texels, no aliasing).
void setRow(float* __restrict o, const std::int16_t* __restrict d, float a) {
    for (int x = 0; x < WrinkleMapBlender::kTile; ++x) o[x] = a * static_cast<float>(d[x]);
}
void addRow(float* __restrict o, const std::int16_t* __restrict d, float a) {
    for (int x = 0; x < WrinkleMapBlender::kTile; ++x) o[x] += a * static_cast<float>(d[x]);
}

}  // namespace

WrinkleMapBlender::WrinkleMapBlender(const std::vector<WrinkleMap>& maps, const WrinkleBlendOptions& o) {
    checkMaps(maps, "WrinkleMapBlender");
    width_ = maps[0].width();
    height_ = maps[0].height();
    threads_ = detail::resolveThreads(o.threads);
    tilesX_ = (width_ + kTile - 1) / kTile;
    tilesY_ = (height_ + kTile - 1) / kTile;
    perTile_.assign(static_cast<size_t>(tilesX_) * tilesY_, {});
    storage_.resize(maps.size());
    scales_.assign(maps.size(), 0.f);
    std::vector<std::vector<int>> stored(maps.size());
    for (size_t k = 0; k < maps.size(); ++k) {
        names_.push_back(maps[k].name);
        const cv::Mat& D = maps[k].displacementMm;
        const bool useMask = o.masked && !maps[k].mask.empty();
        cv::Mat md;  // M_k D_k (a new buffer: assigning into a header of D would write into the caller's map)
        if (useMask) {
            cv::Mat m;
            maps[k].mask.convertTo(m, CV_32F, 1.0 / 255.0);
            md = D.mul(m);
        } else {
            md = D;
        }
        double lo = 0, hi = 0;
        cv::minMaxLoc(md, &lo, &hi);
        const double maxAbs = std::max(std::abs(lo), std::abs(hi));
        if (!(maxAbs > 0)) continue;  // an empty map adds nothing
        scales_[k] = static_cast<float>(maxAbs / 32767.0);
        const float inv = static_cast<float>(32767.0 / maxAbs);
        std::vector<std::int16_t> tile(kTile * kTile);
        for (int ty = 0; ty < tilesY_; ++ty)
            for (int tx = 0; tx < tilesX_; ++tx) {
                bool any = false;
                std::fill(tile.begin(), tile.end(), std::int16_t(0));
                for (int y = 0; y < kTile && ty * kTile + y < height_; ++y) {
                    const float* d = md.ptr<float>(ty * kTile + y) + tx * kTile;
                    for (int x = 0; x < kTile && tx * kTile + x < width_; ++x) {
                        any |= d[x] != 0.f;
                        tile[y * kTile + x] = static_cast<std::int16_t>(std::lround(d[x] * inv));
                    }
                }
                if (!any) continue;
                stored[k].push_back(ty * tilesX_ + tx);
                storage_[k].insert(storage_[k].end(), tile.begin(), tile.end());
            }
    }
    // Pointers only after every map's storage is final.
    for (size_t k = 0; k < maps.size(); ++k)
        for (size_t s = 0; s < stored[k].size(); ++s)
            perTile_[stored[k][s]].push_back({static_cast<int>(k), storage_[k].data() + s * kTile * kTile});
}

double WrinkleMapBlender::quantizationBoundMm(const Eigen::VectorXd& w) const {
    double b = 0;
    for (int k = 0; k < std::min<int>(size(), static_cast<int>(w.size())); ++k) b += std::abs(w[k]) * scales_[k] * 0.5;
    return b + 1e-7;  // float rounding of the sums
}

double WrinkleMapBlender::storedShare() const {
    if (perTile_.empty() || names_.empty()) return 0.0;
    size_t n = 0;
    for (const auto& t : perTile_) n += t.size();
    return double(n) / (double(perTile_.size()) * double(names_.size()));
}

void WrinkleMapBlender::blend(const Eigen::VectorXd& w, cv::Mat& out) const {
    if (w.size() != size())
        throw InvalidInputError("WrinkleMapBlender: " + std::to_string(w.size()) + " weights for " +
                                std::to_string(size()) + " wrinkle maps");
    if (!w.allFinite()) throw InvalidInputError("WrinkleMapBlender: the weights are not finite");
    out.create(height_, width_, CV_32F);
    std::vector<float> wf(size());
    for (int k = 0; k < size(); ++k) wf[k] = static_cast<float>(w[k]);
    detail::parallelRanges(static_cast<long long>(perTile_.size()), threads_, [&](long long b, long long e) {
        for (long long t = b; t < e; ++t) {
            const int tx = static_cast<int>(t % tilesX_), ty = static_cast<int>(t / tilesX_);
            const int x0 = tx * kTile, y0 = ty * kTile;
            const int nx = std::min(kTile, width_ - x0), ny = std::min(kTile, height_ - y0);
            bool first = true;
            for (const Contribution& c : perTile_[t]) {
                const float a = wf[c.map] * scales_[c.map];
                if (a == 0.f) continue;
                for (int y = 0; y < ny; ++y) {
                    float* o = out.ptr<float>(y0 + y) + x0;
                    const std::int16_t* d = c.data + y * kTile;
                    if (nx == kTile) {  // fixed trip count: vectorized
                        if (first) setRow(o, d, a);
                        else addRow(o, d, a);
                    } else if (first)
                        for (int x = 0; x < nx; ++x) o[x] = a * d[x];
                    else
                        for (int x = 0; x < nx; ++x) o[x] += a * d[x];
                }
                first = false;
            }
            if (first)
                for (int y = 0; y < ny; ++y) std::memset(out.ptr<float>(y0 + y) + x0, 0, sizeof(float) * nx);
        }
    });
}

cv::Mat WrinkleMapBlender::blend(const Eigen::VectorXd& weights) const {
    cv::Mat out;
    blend(weights, out);
    return out;
}

cv::Mat blendWrinkleMapsNaive(const std::vector<WrinkleMap>& maps, const Eigen::VectorXd& w, bool masked) {
    checkMaps(maps, "blendWrinkleMapsNaive");
    if (w.size() != static_cast<int>(maps.size()))
        throw InvalidInputError("blendWrinkleMapsNaive: " + std::to_string(w.size()) + " weights for " +
                                std::to_string(maps.size()) + " wrinkle maps");
    cv::Mat out = cv::Mat::zeros(maps[0].displacementMm.size(), CV_32F);
    for (int y = 0; y < out.rows; ++y)
        for (int x = 0; x < out.cols; ++x) {
            double s = 0;
            for (size_t k = 0; k < maps.size(); ++k) {
                double v = maps[k].displacementMm.at<float>(y, x);
                if (masked && !maps[k].mask.empty()) v *= maps[k].mask.at<uchar>(y, x) / 255.0;
                s += w[static_cast<int>(k)] * v;
            }
            out.at<float>(y, x) = static_cast<float>(s);
        }
    return out;
}

Eigen::VectorXd wrinkleMapWeights(const Rig& rig, const std::vector<WrinkleMap>& maps, const Eigen::VectorXd& rigWeights) {
    if (rigWeights.size() != rig.numShapes())
        throw InvalidInputError("wrinkleMapWeights: " + std::to_string(rigWeights.size()) + " weights for " +
                                std::to_string(rig.numShapes()) + " rig shapes");
    Eigen::VectorXd w = Eigen::VectorXd::Zero(static_cast<int>(maps.size()));
    for (size_t k = 0; k < maps.size(); ++k) {
        const int i = rig.find(maps[k].name);
        if (i >= 0) w[static_cast<int>(k)] = rigWeights[i];
    }
    return w;
}

}  // namespace wrinkle
