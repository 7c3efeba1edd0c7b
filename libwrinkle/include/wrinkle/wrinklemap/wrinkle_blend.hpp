/// \file wrinklemap/wrinkle_blend.hpp
/// The paper's Eq. 3 on wrinkle maps: the wrinkle displacement of a frame is
/// D(t) = sum_i alpha_i(t) M_i D_i, with alpha_i(t) the tracked blendshape weights,
/// D_i the per-expression wrinkle maps (wrinklemap/wrinkle_map.hpp) and M_i their
/// region masks (optional: 1 without masking), so a brow raise wrinkles only the
/// forehead even where another map's smoothing left a trace.
///
/// Wrinkles cover a small part of a face, so the blender stores each map as the
/// 64 x 64 tiles where M_i D_i is non-zero and, per frame, adds only those tiles of
/// the maps with non-zero weight; output tiles no map touches are cleared. Tiles are
/// stored as 16-bit codes of M_i D_i (scale max|M_i D_i| / 32767 per map, about 25 nm
/// for a 0.8 mm deep map), which halves the memory a frame reads; the blend differs
/// from the exact sum by at most sum_i |alpha_i| max|M_i D_i| / 65534.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "wrinkle/wrinklemap/wrinkle_map.hpp"
#include "wrinkle/rig.hpp"

namespace wrinkle {

/// Options of WrinkleMapBlender.
struct WrinkleBlendOptions {
    bool masked = true;  ///< multiply each map by its region mask (maps without a mask count as all 1)
    int threads = 0;     ///< 0 = hardware concurrency
};

/// Blends a fixed set of same-size wrinkle maps by per-frame weights (Eq. 3).
/// Immutable after construction; blend() may be called from several threads.
class WrinkleMapBlender {
public:
    static constexpr int kTile = 64;
    WrinkleMapBlender() = default;
    // perTile_ points into storage_: a copy would point into the original's buffers.
    WrinkleMapBlender(const WrinkleMapBlender&) = delete;
    WrinkleMapBlender& operator=(const WrinkleMapBlender&) = delete;
    WrinkleMapBlender(WrinkleMapBlender&&) = default;
    WrinkleMapBlender& operator=(WrinkleMapBlender&&) = default;
    /// Throws InvalidInputError when the maps are empty, invalid or differ in size.
    explicit WrinkleMapBlender(const std::vector<WrinkleMap>& maps, const WrinkleBlendOptions& options = {});

    int size() const { return static_cast<int>(names_.size()); }
    int width() const { return width_; }
    int height() const { return height_; }
    const std::vector<std::string>& names() const { return names_; }
    /// Share of (map, tile) pairs stored, 0..1 (1 = every map covers every tile).
    double storedShare() const;
    /// Largest difference of blend() from the exact sum for these weights (16-bit codes), mm.
    double quantizationBoundMm(const Eigen::VectorXd& weights) const;

    /// out (CV_32F height() x width(), reallocated if needed) = sum_i weights[i] M_i D_i.
    /// weights.size() == size(), else InvalidInputError.
    void blend(const Eigen::VectorXd& weights, cv::Mat& out) const;
    cv::Mat blend(const Eigen::VectorXd& weights) const;

private:
    struct Contribution {
        int map;
        const std::int16_t* data;  ///< kTile * kTile codes, row-major (value = code * scales_[map])
    };
    int width_ = 0, height_ = 0, tilesX_ = 0, tilesY_ = 0, threads_ = 0;
    std::vector<std::string> names_;
    std::vector<std::vector<std::int16_t>> storage_;      ///< per map: its stored tiles, one after another
    std::vector<float> scales_;                           ///< per map: mm per code
    std::vector<std::vector<Contribution>> perTile_;      ///< per output tile: the maps that touch it
};

/// The same sum texel by texel over every full map (the reference and the
/// benchmark's naive baseline).
cv::Mat blendWrinkleMapsNaive(const std::vector<WrinkleMap>& maps, const Eigen::VectorXd& weights, bool masked = true);

/// Per map, the rig weight of the expression it belongs to (maps[k].name in
/// rig.names; 0 for a name the rig lacks). rigWeights.size() == rig.numShapes().
Eigen::VectorXd wrinkleMapWeights(const Rig& rig, const std::vector<WrinkleMap>& maps, const Eigen::VectorXd& rigWeights);

}  // namespace wrinkle
