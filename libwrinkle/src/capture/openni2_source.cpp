// OpenNI2 frame source: a live sensor or an .oni recording (through libOniFile).
// Compiled only when CMake found OpenNI2 (WRINKLE_HAVE_OPENNI2).
#include <OpenNI.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <opencv2/imgproc.hpp>

#include "detail/fs_query.hpp"
#include "wrinkle/capture/frame_sources.hpp"
#include "wrinkle/error.hpp"

namespace wrinkle {
namespace {

std::mutex gMutex;
int gUsers = 0;  // OpenNI::initialize/shutdown reference count

void acquireOpenNI() {
    std::lock_guard<std::mutex> lock(gMutex);
    if (gUsers == 0 && openni::OpenNI::initialize() != openni::STATUS_OK)
        throw IoError(std::string("openni2: initialization failed: ") + openni::OpenNI::getExtendedError());
    ++gUsers;
}
void releaseOpenNI() {
    std::lock_guard<std::mutex> lock(gMutex);
    if (--gUsers == 0) openni::OpenNI::shutdown();
}

Intrinsics intrinsicsOf(const openni::VideoStream& s, int w, int h) {
    Intrinsics k;
    k.width = w;
    k.height = h;
    const double hfov = s.getHorizontalFieldOfView(), vfov = s.getVerticalFieldOfView();
    k.fx = hfov > 0 ? 0.5 * w / std::tan(0.5 * hfov) : 525.0 * w / 640.0;
    k.fy = vfov > 0 ? 0.5 * h / std::tan(0.5 * vfov) : k.fx;
    k.cx = 0.5 * (w - 1);
    k.cy = 0.5 * (h - 1);
    return k;
}

class OpenNI2Source final : public FrameSource {
public:
    explicit OpenNI2Source(const OpenNI2Options& o) : opt_(o) {
        acquireOpenNI();
        try {
            open();
        } catch (...) {
            close();
            releaseOpenNI();
            throw;
        }
    }
    ~OpenNI2Source() override {
        close();
        releaseOpenNI();
    }

    bool next(Frame& f) override {
        if (ended_) return false;
        if (playback_ && total_ >= 0 && read_ >= total_) return (ended_ = true, false);
        f = Frame{};
        f.index = read_;
        openni::VideoStream* streams[] = {&depth_};
        int ready = -1;
        if (openni::OpenNI::waitForAnyStream(streams, 1, &ready, opt_.waitMilliseconds) != openni::STATUS_OK) {
            if (playback_) return (ended_ = true, false);
            ++read_;
            f.status = FrameStatus::kDropped;
            f.message = "openni2: no depth frame within " + std::to_string(opt_.waitMilliseconds) + " ms";
            count(f);
            return true;
        }
        openni::VideoFrameRef d;
        if (depth_.readFrame(&d) != openni::STATUS_OK || !d.isValid()) {
            ++read_;
            f.status = FrameStatus::kCorrupt;
            f.message = std::string("openni2: depth read failed: ") + openni::OpenNI::getExtendedError();
            count(f);
            return true;
        }
        ++read_;
        const int w = d.getWidth(), h = d.getHeight();
        const auto fmt = d.getVideoMode().getPixelFormat();
        const double scale = fmt == openni::PIXEL_FORMAT_DEPTH_100_UM ? 1e-4 : 1e-3;
        cv::Mat raw(h, w, CV_16U, const_cast<void*>(d.getData()), static_cast<size_t>(d.getStrideInBytes()));
        raw.convertTo(f.depth, CV_32F, scale);
        f.timestamp = static_cast<double>(d.getTimestamp()) * 1e-6;
        f.intrinsics = intrinsicsOf(depth_, w, h);
        if (hasColor_) {
            openni::VideoFrameRef c;
            // Colour is best effort: a missing colour frame leaves a depth-only frame.
            openni::VideoStream* cs[] = {&color_};
            if (openni::OpenNI::waitForAnyStream(cs, 1, &ready, playback_ ? 0 : 100) == openni::STATUS_OK &&
                color_.readFrame(&c) == openni::STATUS_OK && c.isValid() &&
                c.getVideoMode().getPixelFormat() == openni::PIXEL_FORMAT_RGB888) {
                cv::Mat rgb(c.getHeight(), c.getWidth(), CV_8UC3, const_cast<void*>(c.getData()),
                            static_cast<size_t>(c.getStrideInBytes()));
                cv::cvtColor(rgb, f.rgb, cv::COLOR_RGB2BGR);
                if (f.rgb.size() != f.depth.size()) cv::resize(f.rgb, f.rgb, f.depth.size(), 0, 0, cv::INTER_AREA);
            }
        }
        count(f);
        return true;
    }
    long long size() const override { return playback_ ? total_ : -1; }
    std::string describe() const override { return "openni2:" + uri_; }

private:
    void open() {
        const bool file = !opt_.uri.empty() && detail::pathExists(opt_.uri);
        if (opt_.uri.empty()) {
            openni::Array<openni::DeviceInfo> list;
            openni::OpenNI::enumerateDevices(&list);
            if (list.getSize() == 0)
                throw IoError("openni2: no device found (connect a depth sensor, or play a recording with oni:FILE)");
        }
        const char* uri = opt_.uri.empty() ? openni::ANY_DEVICE : opt_.uri.c_str();
        if (device_.open(uri) != openni::STATUS_OK) {
            const std::string why = openni::OpenNI::getExtendedError();
            if (file) throw IoError(fileMessage(opt_.uri, "cannot open as an OpenNI2 recording: " + why));
            throw IoError("openni2: no device found or device '" + opt_.uri + "' cannot be opened: " + why);
        }
        deviceOpen_ = true;
        uri_ = device_.getDeviceInfo().getUri();
        if (!device_.hasSensor(openni::SENSOR_DEPTH)) throw IoError("openni2: " + uri_ + " has no depth sensor");
        if (depth_.create(device_, openni::SENSOR_DEPTH) != openni::STATUS_OK)
            throw IoError("openni2: cannot create the depth stream: " + std::string(openni::OpenNI::getExtendedError()));
        playback_ = device_.isFile();
        if (playback_) {
            auto* pc = device_.getPlaybackControl();
            pc->setRepeatEnabled(false);
            pc->setSpeed(-1.0f);  // manual: a frame per read
            total_ = pc->getNumberOfFrames(depth_);
        }
        if (opt_.color && device_.hasSensor(openni::SENSOR_COLOR) &&
            color_.create(device_, openni::SENSOR_COLOR) == openni::STATUS_OK) {
            hasColor_ = true;
            if (!playback_ && device_.isImageRegistrationModeSupported(openni::IMAGE_REGISTRATION_DEPTH_TO_COLOR))
                device_.setImageRegistrationMode(openni::IMAGE_REGISTRATION_DEPTH_TO_COLOR);
            if (!playback_) device_.setDepthColorSyncEnabled(true);
        }
        if (depth_.start() != openni::STATUS_OK)
            throw IoError("openni2: cannot start the depth stream: " + std::string(openni::OpenNI::getExtendedError()));
        if (hasColor_ && color_.start() != openni::STATUS_OK) hasColor_ = false;
    }
    void close() {
        if (hasColor_) color_.stop();
        color_.destroy();
        depth_.stop();
        depth_.destroy();
        if (deviceOpen_) device_.close();
        deviceOpen_ = false;
    }

    OpenNI2Options opt_;
    openni::Device device_;
    openni::VideoStream depth_, color_;
    bool deviceOpen_ = false, hasColor_ = false, playback_ = false, ended_ = false;
    long long total_ = -1, read_ = 0;
    std::string uri_;
};

}  // namespace

bool openni2Available() { return true; }

std::unique_ptr<FrameSource> openOpenNI2(const OpenNI2Options& options) {
    return std::make_unique<OpenNI2Source>(options);
}

}  // namespace wrinkle
