// TUM RGB-D benchmark folder reader (rgb.txt / depth.txt associations).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "detail_source_util.hpp"
#include "detail/fs_query.hpp"
#include "wrinkle/capture/frame_sources.hpp"

namespace wrinkle {
namespace {

struct Entry {
    double t = 0;
    std::string file;
};

std::vector<Entry> readList(const std::string& path, bool required) {
    std::vector<Entry> out;
    std::ifstream in(path);
    if (!in) {
        if (required) throw IoError(fileMessage(path, "cannot open (is this a TUM RGB-D folder?)"));
        return out;
    }
    std::string line;
    int lineNo = 0;
    while (std::getline(in, line)) {
        ++lineNo;
        const auto first = line.find_first_not_of(" \t\r");
        if (first == std::string::npos || line[first] == '#') continue;
        std::istringstream ls(line);
        Entry e;
        if (!(ls >> e.t >> e.file) || !std::isfinite(e.t))
            throw InvalidInputError(fileMessage(path, "line " + std::to_string(lineNo) +
                                                          ": expected 'timestamp filename', got '" + line + "'"));
        out.push_back(std::move(e));
    }
    return out;
}

class TumSource final : public FrameSource {
public:
    TumSource(std::string dir, const TumOptions& o) : dir_(std::move(dir)), opt_(o) {
        if (!detail::isDirectory(dir_)) throw IoError(fileMessage(dir_, "not a folder"));
        if (!(o.depthPerMetre > 0)) throw InvalidInputError("tum: depthPerMetre must be > 0");
        depth_ = readList((std::filesystem::path(dir_) / "depth.txt").string(), true);
        const auto rgb = readList((std::filesystem::path(dir_) / "rgb.txt").string(), false);
        intrinsics_ = detail::resolveIntrinsics(dir_, o.intrinsics, &intrinsicsFrom_);
        associate(rgb);
    }

    bool next(Frame& f) override {
        if (pos_ >= depth_.size()) return false;
        const size_t i = pos_++;
        f = Frame{};
        f.index = static_cast<long long>(i);
        f.timestamp = depth_[i].t;
        f.intrinsics = intrinsics_;
        const auto root = std::filesystem::path(dir_);
        if (match_[i].empty() && opt_.requireRgb) {
            f.status = FrameStatus::kDropped;
            f.message = "depth " + depth_[i].file + ": no rgb within " + std::to_string(opt_.maxTimeDifference) + " s";
        } else {
            detail::loadDepth((root / depth_[i].file).string(), opt_.depthPerMetre, f);
            if (f.status == FrameStatus::kOk) {
                if (!match_[i].empty())
                    detail::loadRgb((root / match_[i]).string(), f);
                else
                    f.message = "depth " + depth_[i].file + ": no rgb within tolerance (depth only)";
            }
        }
        detail::checkFrame(f, (root / depth_[i].file).string(), match_[i].empty() ? "" : (root / match_[i]).string(),
                           intrinsicsFrom_, stats_);
        count(f);
        return true;
    }
    long long size() const override { return static_cast<long long>(depth_.size()); }
    std::string describe() const override {
        return "tum:" + dir_ + " (" + std::to_string(depth_.size()) + " depth frames, " +
               std::to_string(stats_.unmatched) + " without rgb)";
    }

private:
    void associate(const std::vector<Entry>& rgb) {
        struct Cand {
            double dt;
            size_t d, r;
        };
        std::vector<Cand> cands;
        std::vector<size_t> order(rgb.size());
        for (size_t j = 0; j < rgb.size(); ++j) order[j] = j;
        std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return rgb[a].t < rgb[b].t; });
        std::vector<double> ts(rgb.size());
        for (size_t j = 0; j < order.size(); ++j) ts[j] = rgb[order[j]].t;
        for (size_t i = 0; i < depth_.size(); ++i) {
            const double t = depth_[i].t;
            auto lo = std::lower_bound(ts.begin(), ts.end(), t - opt_.maxTimeDifference);
            for (auto it = lo; it != ts.end() && *it <= t + opt_.maxTimeDifference; ++it)
                cands.push_back({std::abs(*it - t), i, order[static_cast<size_t>(it - ts.begin())]});
        }
        std::sort(cands.begin(), cands.end(), [](const Cand& a, const Cand& b) { return a.dt < b.dt; });
        match_.assign(depth_.size(), std::string());
        std::vector<char> rgbUsed(rgb.size(), 0), depthUsed(depth_.size(), 0);
        for (const auto& c : cands) {
            if (depthUsed[c.d] || rgbUsed[c.r]) continue;
            depthUsed[c.d] = rgbUsed[c.r] = 1;
            match_[c.d] = rgb[c.r].file;
        }
        for (size_t i = 0; i < depth_.size(); ++i)
            if (!depthUsed[i]) ++stats_.unmatched;
    }

    std::string dir_;
    TumOptions opt_;
    Intrinsics intrinsics_;
    std::string intrinsicsFrom_;
    std::vector<Entry> depth_;
    std::vector<std::string> match_;  // rgb file per depth entry ("" = none)
    size_t pos_ = 0;
};

}  // namespace

std::unique_ptr<FrameSource> openTumFolder(const std::string& dir, const TumOptions& options) {
    return std::make_unique<TumSource>(dir, options);
}

}  // namespace wrinkle
