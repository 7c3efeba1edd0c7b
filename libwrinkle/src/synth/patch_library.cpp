// Exemplar window library of one pyramid level and its k-NN enrichment tables:
// for every exemplar window, the k most similar windows of the whole set (other
// than its own trivial neighbourhood), found by a k-NN PatchMatch of the set
// against itself with NN-descent style "neighbours of neighbours" candidates.
// Computed once per set and level, cached as cache_knn_<hash>.bin beside the set.
#include <algorithm>
#include <cstring>
#include <fstream>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "synth/detail_patches.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/io/atomic_file.hpp"

namespace wrinkle::synth_detail {

void addExemplar(PatchLibrary& lib, const cv::Mat& gx, const cv::Mat& gy, const cv::Mat& h, const cv::Mat& valid) {
    if (int(lib.ex.size()) >= kMaxExemplars)
        throw InvalidInputError("synthesize: at most " + std::to_string(kMaxExemplars) + " exemplars per set");
    if (h.cols > kMaxExemplarSide || h.rows > kMaxExemplarSide)
        throw InvalidInputError("synthesize: an exemplar of " + std::to_string(h.cols) + "x" + std::to_string(h.rows) +
                                " px at the set's pitch; at most " + std::to_string(kMaxExemplarSide) + " per side");
    ExemplarLevel L;
    L.W = h.cols;
    L.H = h.rows;
    L.h = h.clone();
    L.data.assign(size_t(L.W) * L.H * kChannels, 0.f);
    L.texel.assign(size_t(L.W) * L.H, 0);
    for (int y = 0; y < L.H; ++y)
        for (int x = 0; x < L.W; ++x) {
            float* d = &L.data[(size_t(y) * L.W + x) * kChannels];
            const bool ok = valid.at<uchar>(y, x) != 0;
            L.texel[size_t(y) * L.W + x] = ok;
            d[0] = ok ? gx.at<float>(y, x) : 0.f;
            d[1] = ok ? gy.at<float>(y, x) : 0.f;
            d[2] = ok ? lib.sqrtLambda * h.at<float>(y, x) : 0.f;
        }
    cv::Mat eroded;
    cv::erode(valid, eroded, cv::Mat::ones(lib.w, lib.w, CV_8U), cv::Point(-1, -1), 1, cv::BORDER_CONSTANT, 0);
    L.valid.assign(size_t(L.W) * L.H, 0);
    for (int y = lib.r; y < L.H - lib.r; ++y)
        for (int x = lib.r; x < L.W - lib.r; ++x)
            if (eroded.at<uchar>(y, x)) {
                L.valid[size_t(y) * L.W + x] = 1;
                L.centres.push_back(y * L.W + x);
            }
    if (lib.cum.empty()) lib.cum.push_back(0);
    lib.cum.push_back(lib.cum.back() + int64_t(L.centres.size()));
    lib.ex.push_back(std::move(L));
}

void quantizeLibrary(PatchLibrary& lib) {
    // Scales from the largest |value|, unless a few outliers (a specular hot pixel in a
    // scan's texture) lie beyond 4x the 99.9th percentile: then from that bound, and the
    // outliers clamp, so that they do not coarsen every other texel's steps. On the Lee
    // Perry-Smith and built-in sets (texture and relit) the largest value is 1.4-2.5x the
    // 99.9th percentile: the bound changes nothing there.
    size_t total = 0;
    for (const ExemplarLevel& L : lib.ex) total += L.data.size() / kChannels;
    const size_t stride = std::max<size_t>(1, total / 32768);
    std::vector<float> g, h;
    float gmax = 0, hmax = 0;
    for (const ExemplarLevel& L : lib.ex)
        for (size_t i = 0, t = 0; i < L.data.size(); i += kChannels, ++t) {
            const float a = std::fabs(L.data[i]), b = std::fabs(L.data[i + 1]), c = std::fabs(L.data[i + 2]);
            gmax = std::max({gmax, a, b});
            hmax = std::max(hmax, c);
            if (t % stride == 0) {
                g.push_back(a);
                g.push_back(b);
                h.push_back(c);
            }
        }
    auto bound = [](std::vector<float>& v, float largest) {
        if (v.empty()) return largest;
        auto k = v.begin() + std::ptrdiff_t(double(v.size() - 1) * 0.999);
        std::nth_element(v.begin(), k, v.end());
        return *k > 0 ? std::min(largest, 4.f * *k) : largest;
    };
    gmax = bound(g, gmax);
    hmax = bound(h, hmax);
    lib.gradScale = gmax > 0 && std::isfinite(gmax) ? float(kQuantMax) / gmax : 1.f;
    lib.heightScale = hmax > 0 && std::isfinite(hmax) ? float(kQuantMax) / hmax : 1.f;
    for (ExemplarLevel& L : lib.ex) {
        L.q.resize(L.data.size());
        for (size_t i = 0; i < L.data.size(); i += kChannels) {
            L.q[i] = quantize(L.data[i], lib.gradScale);
            L.q[i + 1] = quantize(L.data[i + 1], lib.gradScale);
            L.q[i + 2] = quantize(L.data[i + 2], lib.heightScale);
            L.q[i + 3] = 0;
        }
    }
}

uint64_t libraryHash(const PatchLibrary& lib) {
    uint64_t h = 1469598103934665603ull;
    auto eat = [&](const void* p, size_t n) {
        const auto* b = static_cast<const unsigned char*>(p);
        for (size_t i = 0; i < n; ++i) { h ^= b[i]; h *= 1099511628211ull; }
    };
    eat(&lib.w, sizeof lib.w);
    eat(&lib.sqrtLambda, sizeof lib.sqrtLambda);
    for (const auto& L : lib.ex) {
        eat(&L.W, sizeof L.W);
        eat(&L.H, sizeof L.H);
        eat(L.data.data(), L.data.size() * sizeof(float));
        eat(L.valid.data(), L.valid.size());
    }
    return h;
}

namespace {

constexpr uint32_t kMagic = 0x4E4E4B57;  // "WKNN"
constexpr uint32_t kVersion = 3;  // 3: 4-byte Match

bool loadCache(PatchLibrary& lib, int k, uint64_t hash, const std::string& file) {
    std::ifstream in(file, std::ios::binary);
    if (!in) return false;
    uint32_t magic = 0, version = 0, n = 0, kk = 0;
    uint64_t hh = 0;
    in.read(reinterpret_cast<char*>(&magic), 4).read(reinterpret_cast<char*>(&version), 4);
    in.read(reinterpret_cast<char*>(&hh), 8).read(reinterpret_cast<char*>(&n), 4).read(reinterpret_cast<char*>(&kk), 4);
    if (!in || magic != kMagic || version != kVersion || hh != hash || n != lib.ex.size() || int(kk) != k) return false;
    std::vector<KnnTable> tables(n);
    for (uint32_t e = 0; e < n; ++e) {
        tables[e].resize(size_t(lib.ex[e].W) * lib.ex[e].H * k);
        in.read(reinterpret_cast<char*>(tables[e].data()), std::streamsize(tables[e].size() * sizeof(Match)));
    }
    if (!in) return false;
    for (uint32_t e = 0; e < n; ++e)
        for (const Match& m : tables[e])
            if (m.e >= int(n) || (m.e >= 0 && !lib.ex[m.e].isValid(m.x, m.y))) return false;
    lib.k = k;
    lib.knn = std::move(tables);
    return true;
}

void saveCache(const PatchLibrary& lib, uint64_t hash, const std::string& file) {
    writeAtomically(file, [&](const std::string& tmp) {
        std::ofstream out(tmp, std::ios::binary);
        const uint32_t n = uint32_t(lib.ex.size()), kk = uint32_t(lib.k);
        out.write(reinterpret_cast<const char*>(&kMagic), 4).write(reinterpret_cast<const char*>(&kVersion), 4);
        out.write(reinterpret_cast<const char*>(&hash), 8).write(reinterpret_cast<const char*>(&n), 4);
        out.write(reinterpret_cast<const char*>(&kk), 4);
        for (const auto& t : lib.knn) out.write(reinterpret_cast<const char*>(t.data()), std::streamsize(t.size() * sizeof(Match)));
        if (!out) throw std::runtime_error("write failed");
    });
}

}  // namespace

bool buildKnn(PatchLibrary& lib, int k, int threads, uint64_t seed, const std::string& cacheFile) {
    lib.k = 0;
    lib.knn.clear();
    if (k <= 0) return false;
    const uint64_t hash = libraryHash(lib);
    if (!cacheFile.empty() && loadCache(lib, k, hash, cacheFile)) return true;

    const int E = int(lib.ex.size());
    std::vector<KnnTable> tab(E);
    std::vector<std::vector<float>> dst(E);
    const float inf = std::numeric_limits<float>::infinity();
    const DistanceWeights weights(lib, true);
    for (int e = 0; e < E; ++e) {
        tab[e].assign(size_t(lib.ex[e].W) * lib.ex[e].H * k, Match{});
        dst[e].assign(tab[e].size(), inf);
    }
    // tasks = (exemplar, band of rows)
    std::vector<std::pair<int, int>> tasks;
    for (int e = 0; e < E; ++e)
        for (int y0 = 0; y0 < lib.ex[e].H; y0 += kBandRows) tasks.emplace_back(e, y0);

    const int sweeps = 2;  // + the random initialisation; enough for enrichment candidates
    for (int sweep = 0; sweep <= sweeps; ++sweep) {
        const std::vector<KnnTable> snap = tab;
        const bool fwd = sweep % 2 == 0;
        const int dir = fwd ? 1 : -1;
        parallelFor(int(tasks.size()), threads, [&](int ti) {
            const int e = tasks[ti].first, y0 = tasks[ti].second;
            const ExemplarLevel& L = lib.ex[e];
            const int y1 = std::min(L.H, y0 + kBandRows);
            Rng rng(mixSeed(seed, sweep, ti, 0x5EED));
            for (int yy = 0; yy < y1 - y0; ++yy) {
                const int y = fwd ? y0 + yy : y1 - 1 - yy;
                for (int xx = 0; xx < L.W; ++xx) {
                    const int x = fwd ? xx : L.W - 1 - xx;
                    if (!L.isValid(x, y)) continue;
                    Match self;
                    self.e = int16_t(e); self.x = int16_t(x); self.y = int16_t(y);
                    const int16_t* sw = lib.window(self);
                    const size_t ss = lib.stride(e);
                    Match* list = &tab[e][(size_t(y) * L.W + x) * k];
                    float* ld = &dst[e][(size_t(y) * L.W + x) * k];
                    auto tryMatch = [&](const Match& m) {
                        if (m.e < 0 || !lib.ex[m.e].isValid(m.x, m.y)) return;
                        if (m.e == e && std::abs(m.x - x) < lib.w && std::abs(m.y - y) < lib.w) return;
                        for (int q = 0; q < k; ++q) if (list[q] == m) return;
                        const float d = windowDistance(sw, ss, lib.window(m), lib.stride(m.e), lib.w, weights, ld[k - 1]);
                        if (d >= ld[k - 1]) return;
                        int q = k - 1;
                        while (q > 0 && ld[q - 1] > d) { ld[q] = ld[q - 1]; list[q] = list[q - 1]; --q; }
                        ld[q] = d; list[q] = m;
                    };
                    if (sweep == 0) {
                        for (int q = 0; q < 2 * k; ++q) tryMatch(lib.randomCentre(rng));
                        continue;
                    }
                    // propagation from the previous pixel / row (own band: current; else snapshot)
                    if (L.isValid(x - dir, y)) {
                        const Match* nb = &tab[e][(size_t(y) * L.W + x - dir) * k];
                        for (int q = 0; q < k; ++q) { Match m = nb[q]; m.x = int16_t(m.x + dir); tryMatch(m); }
                    }
                    if (L.isValid(x, y - dir)) {
                        const bool own = (y - dir) >= y0 && (y - dir) < y1;
                        const Match* nb = &(own ? tab : snap)[e][(size_t(y - dir) * L.W + x) * k];
                        for (int q = 0; q < k; ++q) { Match m = nb[q]; m.y = int16_t(m.y + dir); tryMatch(m); }
                    }
                    // neighbours of the two best neighbours (previous sweep's lists)
                    Match cur[2];
                    const int kc = std::min(k, 2);
                    std::copy(list, list + kc, cur);
                    for (int q = 0; q < kc; ++q) {
                        if (cur[q].e < 0) continue;
                        const Match* nn = &snap[cur[q].e][(size_t(cur[q].y) * lib.ex[cur[q].e].W + cur[q].x) * k];
                        for (int s = 0; s < k; ++s) tryMatch(nn[s]);
                    }
                    // random search around the best, and random candidates
                    for (int s = 0, R = std::max(L.W, L.H) / 4; s < 3 && list[0].e >= 0; ++s, R = std::max(1, R / 4)) {
                        const ExemplarLevel& M = lib.ex[list[0].e];
                        Match m = list[0];
                        m.x = int16_t(std::clamp(m.x + rng.below(2 * R + 1) - R, 0, M.W - 1));
                        m.y = int16_t(std::clamp(m.y + rng.below(2 * R + 1) - R, 0, M.H - 1));
                        tryMatch(m);
                    }
                    tryMatch(lib.randomCentre(rng));
                }
            }
        });
    }
    lib.k = k;
    lib.knn = std::move(tab);
    if (!cacheFile.empty()) {
        try {
            saveCache(lib, hash, cacheFile);
        } catch (const std::exception&) {
            // a read-only set folder only costs the recomputation next time
        }
    }
    return false;
}

}  // namespace wrinkle::synth_detail
