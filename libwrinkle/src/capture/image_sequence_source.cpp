// Numbered image-sequence reader: DIR/rgb/000000.png + DIR/depth/000000.png, ...
#include <cstdio>
#include <filesystem>

#include "detail_source_util.hpp"
#include "detail/fs_query.hpp"
#include "wrinkle/capture/frame_sources.hpp"

namespace wrinkle {
namespace {

std::string formatPath(const std::string& dir, const std::string& pattern, int index) {
    if (pattern.empty()) return {};
    char buf[1024];
    std::snprintf(buf, sizeof buf, pattern.c_str(), index);
    return (std::filesystem::path(dir) / buf).string();
}

class ImageSequenceSource final : public FrameSource {
public:
    ImageSequenceSource(std::string dir, const ImageSequenceOptions& o) : dir_(std::move(dir)), opt_(o) {
        if (!detail::isDirectory(dir_)) throw IoError(fileMessage(dir_, "not a folder"));
        if (o.depthPattern.empty() || o.depthPattern.find('%') == std::string::npos)
            throw InvalidInputError("images: depthPattern must contain a printf index such as %06d");
        if (!(o.fps > 0) || !(o.depthPerMetre > 0)) throw InvalidInputError("images: fps and depthPerMetre must be > 0");
        intrinsics_ = detail::resolveIntrinsics(dir_, o.intrinsics, &intrinsicsFrom_);
        // The last index with a depth or rgb file; gaps before it are dropped frames.
        int misses = 0;
        for (int i = o.firstIndex; misses < 1000; ++i) {
            const bool any = detail::pathExists(formatPath(dir_, o.depthPattern, i)) ||
                             (!o.rgbPattern.empty() && detail::pathExists(formatPath(dir_, o.rgbPattern, i)));
            if (any) {
                last_ = i;
                misses = 0;
            } else {
                ++misses;
            }
        }
        if (last_ < o.firstIndex)
            throw IoError(fileMessage(formatPath(dir_, o.depthPattern, o.firstIndex), "no frames found"));
        pos_ = o.firstIndex;
    }

    bool next(Frame& f) override {
        if (pos_ > last_) return false;
        const int i = pos_++;
        f = Frame{};
        f.index = i - opt_.firstIndex;
        f.timestamp = f.index / opt_.fps;
        f.intrinsics = intrinsics_;
        const std::string depthPath = formatPath(dir_, opt_.depthPattern, i), rgbPath = formatPath(dir_, opt_.rgbPattern, i);
        detail::loadDepth(depthPath, opt_.depthPerMetre, f);
        if (f.status == FrameStatus::kOk) detail::loadRgb(rgbPath, f);
        detail::checkFrame(f, depthPath, rgbPath, intrinsicsFrom_, stats_);
        count(f);
        return true;
    }
    long long size() const override { return last_ - opt_.firstIndex + 1; }
    std::string describe() const override { return "images:" + dir_ + " (" + std::to_string(size()) + " frames)"; }

private:
    std::string dir_;
    ImageSequenceOptions opt_;
    Intrinsics intrinsics_;
    std::string intrinsicsFrom_;
    int last_ = -1;
    int pos_ = 0;
};

}  // namespace

std::unique_ptr<FrameSource> openImageSequence(const std::string& dir, const ImageSequenceOptions& options) {
    return std::make_unique<ImageSequenceSource>(dir, options);
}

}  // namespace wrinkle
