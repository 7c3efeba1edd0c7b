// Nearest-neighbour engines of the M-step (paper 3.3): exact brute force (the
// oracle) and PatchMatch (Barnes et al. 2009) with propagation, random search,
// random candidates over all exemplars and k-NN enrichment (Barnes et al. 2010).
// Work is split into fixed bands of kBandRows rows with one generator each;
// reads across a band boundary use the field as it was at the start of the
// sweep, so the result depends on the seed only, not on the thread count.
#include <algorithm>
#include <cmath>
#include <limits>

#include "synth/detail_patches.hpp"

namespace wrinkle::synth_detail {

void parallelFor(int n, int threads, const std::function<void(int)>& fn) {
    threads = std::max(1, std::min(threads, n));
    if (threads == 1) {
        for (int i = 0; i < n; ++i) fn(i);
        return;
    }
    std::atomic<int> next{0};
    auto worker = [&] {
        for (int i = next++; i < n; i = next++) fn(i);
    };
    std::vector<std::thread> pool;
    for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
    worker();
    for (auto& th : pool) th.join();
}

Match PatchLibrary::randomCentre(Rng& rng) const {
    const int64_t total = cum.back();
    const int64_t i = static_cast<int64_t>((static_cast<uint64_t>(rng.next()) << 20 ^ rng.next()) % uint64_t(total));
    const int e = static_cast<int>(std::upper_bound(cum.begin(), cum.end(), i) - cum.begin()) - 1;
    const int c = ex[e].centres[size_t(i - cum[e])];
    Match m;
    m.e = int16_t(e);
    m.x = int16_t(c % ex[e].W);
    m.y = int16_t(c / ex[e].W);
    return m;
}

namespace {

int bandCount(const TargetLevel& t) { return (t.H + kBandRows - 1) / kBandRows; }

}  // namespace

void randomInit(const PatchLibrary& lib, const TargetLevel& t, std::vector<Match>& nnf, uint64_t seed, int threads) {
    nnf.assign(t.centres.size(), Match{});
    parallelFor(bandCount(t), threads, [&](int b) {
        Rng rng(mixSeed(seed, 0xA11, b));
        const int y0 = b * kBandRows, y1 = std::min(t.H, y0 + kBandRows);
        for (int i = t.rowStart[y0]; i < t.rowStart[y1]; ++i) nnf[i] = lib.randomCentre(rng);
    });
}

void computeDistances(const PatchLibrary& lib, const TargetLevel& t, const std::vector<Match>& nnf,
                      std::vector<float>& dist, bool useHeight, int threads) {
    dist.assign(t.centres.size(), 0.f);
    const DistanceWeights hw(lib, useHeight);
    const float inf = std::numeric_limits<float>::infinity();
    parallelFor(bandCount(t), threads, [&](int b) {
        const int y0 = b * kBandRows, y1 = std::min(t.H, y0 + kBandRows);
        for (int i = t.rowStart[y0]; i < t.rowStart[y1]; ++i)
            dist[i] = windowDistance(t.window(i), t.stride(), lib.window(nnf[i]), lib.stride(nnf[i].e), lib.w, hw, inf);
    });
}

void exactSearch(const PatchLibrary& lib, const TargetLevel& t, std::vector<Match>& nnf, std::vector<float>& dist,
                 bool useHeight, int threads) {
    const DistanceWeights hw(lib, useHeight);
    if (nnf.size() != t.centres.size()) randomInit(lib, t, nnf, 1, threads);
    computeDistances(lib, t, nnf, dist, useHeight, threads);  // exact: a warm start only tightens the bound
    parallelFor(static_cast<int>(t.centres.size() + 63) / 64, threads, [&](int chunk) {
        const size_t i0 = size_t(chunk) * 64, i1 = std::min(t.centres.size(), i0 + 64);
        for (size_t i = i0; i < i1; ++i) {
            const int16_t* tw = t.window(int(i));
            Match best = nnf[i];
            float bd = dist[i];
            for (int e = 0; e < int(lib.ex.size()); ++e) {
                const ExemplarLevel& L = lib.ex[e];
                const size_t es = lib.stride(e);
                for (int c : L.centres) {
                    const int x = c % L.W, y = c / L.W;
                    const int16_t* ew = L.q.data() + (size_t(y - lib.r) * L.W + (x - lib.r)) * kChannels;
                    const float d = windowDistance(tw, t.stride(), ew, es, lib.w, hw, bd);
                    if (d < bd) {
                        bd = d;
                        best.e = int16_t(e); best.x = int16_t(x); best.y = int16_t(y);
                    }
                }
            }
            nnf[i] = best;
            dist[i] = bd;
        }
    });
}

void patchMatchSearch(const PatchLibrary& lib, const TargetLevel& t, std::vector<Match>& nnf,
                      std::vector<float>& dist, const SearchParams& p) {
    const DistanceWeights hw(lib, p.useHeight);
    const size_t ts = t.stride();
    const int bands = bandCount(t);

    // random-search radii per exemplar, from half its side down to 1 (geometric)
    std::vector<std::vector<int>> radii(lib.ex.size());
    for (size_t e = 0; e < lib.ex.size(); ++e) {
        const float rmax = 0.5f * float(std::max(lib.ex[e].W, lib.ex[e].H));
        for (int s = 0; s < p.searchSteps; ++s) {
            const float f = p.searchSteps > 1 ? float(s) / float(p.searchSteps - 1) : 1.f;
            radii[e].push_back(std::max(1, int(std::pow(rmax, 1.f - f))));
        }
    }
    for (int sweep = 0; sweep < p.sweeps; ++sweep) {
        // A reused buffer (a fresh 2 MB copy per sweep was mostly page faults). The workers
        // read it through the reference: a thread_local named inside the lambda would be
        // each worker's own, empty one.
        static thread_local std::vector<Match> snapshotBuffer;
        std::vector<Match>& snapshot = snapshotBuffer;
        snapshot.assign(nnf.begin(), nnf.end());
        // enriched[i]: pixel i's match had its k-NN list tried in this call (this target):
        // when the match is still the same, those candidates lost before and lose again
        // (bd only falls), so the list is skipped; the result is the same, for less work
        static thread_local std::vector<uint8_t> enrichedBuffer;
        std::vector<uint8_t>& enriched = enrichedBuffer;
        if (sweep == 0) enriched.assign(nnf.size(), 0);
        const bool fwd = sweep % 2 == 0;
        const int dir = fwd ? 1 : -1;
        parallelFor(bands, p.threads, [&](int b) {
            Rng rng(mixSeed(p.seed, sweep, b, 0xBEEF));
            const int y0 = b * kBandRows, y1 = std::min(t.H, y0 + kBandRows);
            for (int yy = 0; yy < y1 - y0; ++yy) {
                const int y = fwd ? y0 + yy : y1 - 1 - yy;
                const int ra = t.rowStart[y], rb = t.rowStart[y + 1];
                for (int k = 0; k < rb - ra; ++k) {
                    const int i = fwd ? ra + k : rb - 1 - k;
                    const int x = t.centres[i] % t.W;
                    const int16_t* tw = t.window(i);
                    const Match start = nnf[i];
                    Match best = start;
                    float bd = dist[i];
                    auto tryMatch = [&](const Match& m) {
                        if (m == best) return;
                        const float d = windowDistance(tw, ts, lib.window(m), lib.stride(m.e), lib.w, hw, bd);
                        if (d < bd) { bd = d; best = m; }
                    };
                    // propagation from the four neighbours (the previous ones first); reads
                    // across the band boundary use the sweep's snapshot (determinism)
                    for (int side = 0; side < (p.bothSides ? 2 : 1); ++side) {
                        const int d = side == 0 ? dir : -dir;
                        // After the first sweep, the next pixel and the next row of this band
                        // still hold the previous sweep's final matches, which that sweep (the
                        // other direction) already tried here as its previous side: they lost
                        // and lose again (bd only falls), so only other bands' rows are tried.
                        const bool tried = side == 1 && sweep > 0;
                        const int nx = x - d;
                        if (!tried && nx >= 0 && nx < t.W) {
                            const int j = t.centreAt[size_t(y) * t.W + nx];
                            if (j >= 0) {
                                Match m = nnf[j];
                                m.x = int16_t(m.x + d);
                                if (lib.ex[m.e].isValid(m.x, m.y)) tryMatch(m);
                            }
                        }
                        const int ny = y - d;
                        if (ny >= 0 && ny < t.H && !(tried && ny >= y0 && ny < y1)) {
                            const int j = t.centreAt[size_t(ny) * t.W + x];
                            if (j >= 0) {
                                Match m = (ny >= y0 && ny < y1) ? nnf[j] : snapshot[j];
                                m.y = int16_t(m.y + d);
                                if (lib.ex[m.e].isValid(m.x, m.y)) tryMatch(m);
                            }
                        }
                    }
                    // enrichment: the k exemplar windows most similar to the current match
                    const Match cur = best;
                    const bool enrich = p.enrichment && lib.k > 0;
                    if (enrich && !(enriched[i] && cur == start)) {
                        const Match* nb = lib.neighbours(cur);
                        for (int q = 0; q < lib.k; ++q)
                            if (nb[q].e >= 0) tryMatch(nb[q]);
                    }
                    // random search around the current match, radii from half the side down to 1
                    {
                        const ExemplarLevel& L = lib.ex[best.e];
                        const std::vector<int>& radius = radii[size_t(best.e)];
                        for (int s = 0; s < p.searchSteps; ++s) {
                            const int R = radius[size_t(s)];
                            const Match c = best;
                            Match m = c;
                            m.x = int16_t(std::clamp(c.x + rng.below(2 * R + 1) - R, lib.r, L.W - 1 - lib.r));
                            m.y = int16_t(std::clamp(c.y + rng.below(2 * R + 1) - R, lib.r, L.H - 1 - lib.r));
                            if (L.isValid(m.x, m.y)) tryMatch(m);
                        }
                    }
                    for (int q = 0; q < p.randomCandidates; ++q) tryMatch(lib.randomCentre(rng));
                    enriched[i] = enrich && best == cur;
                    nnf[i] = best;
                    dist[i] = bd;
                }
            }
        });
    }
}

}  // namespace wrinkle::synth_detail
