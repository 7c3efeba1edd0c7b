// OpenNI2 frame source: a live sensor or an .oni recording (through libOniFile).
// Compiled only when CMake found OpenNI2 (WRINKLE_HAVE_OPENNI2).
//
// Live: one wait on depth + colour at a time; a depth frame is paired with the
// newest colour frame. Playback: the player runs in manual mode (one record per
// poke), so every depth frame is read in file order; a depth frame is held until
// the next one (or the last) is read, then paired with the nearest colour frame
// read around it. All frame data is copied out of OpenNI before next() returns:
// no VideoFrameRef outlives a call, so streams can be stopped at any time.
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <opencv2/imgproc.hpp>
#include <thread>
#include <unistd.h>

#include "detail/fs_query.hpp"
#include "detail_openni2.hpp"
#include "wrinkle/capture/frame_sources.hpp"
#include "wrinkle/capture/oni_file.hpp"
#include "wrinkle/error.hpp"

namespace wrinkle {
namespace {

using Clock = std::chrono::steady_clock;

std::string sizeText(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

// Ends the stream when OpenNI reports our device as gone (called on a driver thread).
class DisconnectWatch final : public openni::OpenNI::DeviceDisconnectedListener {
public:
    std::string uri;
    std::atomic<bool> gone{false};
    void onDeviceDisconnected(const openni::DeviceInfo* info) override {
        if (info && uri == info->getUri()) gone = true;
    }
};

struct ColorFrame {
    cv::Mat bgr;
    unsigned long long ts = 0;  // microseconds, device clock
    std::chrono::steady_clock::time_point arrived;
};

class OpenNI2Source final : public FrameSource {
public:
    explicit OpenNI2Source(const OpenNI2Options& o) : opt_(o), depthGuard_(depth_), colorGuard_(color_) {
        checkFile();  // a bad .oni is refused before OpenNI is loaded
        try {
            detail::acquireOpenNI();
        } catch (...) {
            removeRepaired();
            throw;
        }
        try {
            open();
        } catch (...) {
            close();
            detail::releaseOpenNI();
            throw;
        }
    }
    ~OpenNI2Source() override {
        close();
        detail::releaseOpenNI();
    }

    bool next(Frame& f) override { return playback_ ? nextPlayback(f) : nextLive(f); }
    long long size() const override { return playback_ ? total_ : -1; }
    std::string describe() const override {
        if (playback_) return "oni:" + opt_.uri + " (" + std::to_string(total_) + " depth frames" + (hasColor_ ? " + colour" : "") + ")";
        return "openni2:" + uri_ + (hasColor_ ? " (depth + colour)" : " (depth only)");
    }

private:
    // --- reading -------------------------------------------------------------
    enum class Got { kDepth, kColor, kTimeout, kError };

    // Waits up to timeoutMs for a frame of either stream and copies it out.
    Got readAny(int timeoutMs, Frame& depth, ColorFrame& color, unsigned& driverIndex) {
        openni::VideoStream* streams[2] = {&depth_, &color_};
        int ready = -1;
        if (openni::OpenNI::waitForAnyStream(streams, hasColor_ ? 2 : 1, &ready, std::max(0, timeoutMs)) !=
            openni::STATUS_OK)
            return Got::kTimeout;
        openni::VideoFrameRef ref;
        if (streams[ready]->readFrame(&ref) != openni::STATUS_OK || !ref.isValid()) {
            depth.status = FrameStatus::kCorrupt;
            depth.message = std::string("openni2: ") + (ready == 0 ? "depth" : "colour") +
                            " read failed: " + detail::openniError();
            return ready == 0 ? Got::kError : Got::kColor;  // a failed colour read leaves `color` empty
        }
        if (ready == 1) {
            color.ts = ref.getTimestamp();
            std::string why;
            if (!detail::copyColorFrame(ref, color.bgr, why)) stats_.note("openni2: " + why + ": depth only");
            return Got::kColor;
        }
        driverIndex = static_cast<unsigned>(ref.getFrameIndex());
        if (detail::copyDepthFrame(ref, depth)) depth.intrinsics = intrinsicsFor(depth.depth.cols, depth.depth.rows);
        return Got::kDepth;
    }

    // Intrinsics of a w x h depth image (recomputed when a device changes size).
    Intrinsics intrinsicsFor(int w, int h) {
        if (w != kSize_.width || h != kSize_.height) {
            std::string note;
            k_ = detail::intrinsicsFromFov(registered_ ? color_ : depth_, w, h, &note);
            kSize_ = cv::Size(w, h);
            stats_.note("openni2: " + sizeText(w, h) + " depth: " + note);
        }
        return k_;
    }

    // Puts `c` into `f` when it is close enough in time; resizes or drops it on a size mismatch.
    void attachColor(Frame& f, const ColorFrame& c, double toleranceS) {
        if (c.bgr.empty() || std::abs(double(c.ts) * 1e-6 - f.timestamp) > toleranceS) return;
        if (c.bgr.size() == f.depth.size()) {
            f.rgb = c.bgr;
            return;
        }
        const cv::Size cs = c.bgr.size(), ds = f.depth.size();
        if (static_cast<long long>(cs.width) * ds.height == static_cast<long long>(cs.height) * ds.width) {
            cv::resize(c.bgr, f.rgb, ds, 0, 0, cs.width > ds.width ? cv::INTER_AREA : cv::INTER_LINEAR);
            stats_.note("openni2: colour " + sizeText(cs.width, cs.height) + " resized to the depth size " +
                        sizeText(ds.width, ds.height));
        } else {
            stats_.note("openni2: colour " + sizeText(cs.width, cs.height) + " and depth " + sizeText(ds.width, ds.height) +
                        " have different aspect ratios: depth only");
        }
    }

    bool endStream(const std::string& reason) {
        ended_ = true;
        stats_.endReason = reason;
        return false;
    }

    bool nextLive(Frame& f) {
        if (ended_) return false;
        const auto start = Clock::now();
        const auto dropAt = start + std::chrono::milliseconds(opt_.waitMilliseconds);
        for (;;) {
            if (disconnect_.gone)
                return endStream("openni2: device " + uri_ + " was disconnected after " + std::to_string(read_) + " frames");
            const auto now = Clock::now();
            const auto lostAt = lastDepthAt_ + std::chrono::milliseconds(opt_.lostAfterMilliseconds);
            if (now >= lostAt)
                return endStream("openni2: no depth frame from " + uri_ + " for " + std::to_string(opt_.lostAfterMilliseconds) +
                                 " ms after " + std::to_string(read_) + " frames (device disconnected or stalled)");
            if (now >= dropAt) {
                f = Frame{};
                f.index = read_++;
                f.status = FrameStatus::kDropped;
                f.message = "openni2: no depth frame within " + std::to_string(opt_.waitMilliseconds) + " ms";
                count(f);
                return true;
            }
            const auto until = std::min(dropAt, lostAt);
            const int waitMs =
                std::max(1, int(std::chrono::duration_cast<std::chrono::milliseconds>(until - now).count()));
            Frame d;
            ColorFrame c;
            unsigned idx = 0;
            const Got got = readAny(waitMs, d, c, idx);
            if (got == Got::kTimeout) continue;
            if (got == Got::kColor) {
                if (!c.bgr.empty()) latestColor_ = c, latestColor_.arrived = Clock::now();
                continue;
            }
            lastDepthAt_ = Clock::now();
            if (got == Got::kDepth && lastIndex_ > 0 && idx > lastIndex_ + 1) stats_.skipped += idx - lastIndex_ - 1;
            if (idx > 0) lastIndex_ = idx;
            f = std::move(d);
            f.index = read_++;
            // Live: the newest colour frame if it arrived within 100 ms (device clocks of the
            // two streams need not agree: the Dummy's are two frame counters).
            if (f.status == FrameStatus::kOk && hasColor_ && !latestColor_.bgr.empty() &&
                Clock::now() - latestColor_.arrived <= std::chrono::milliseconds(100)) {
                ColorFrame c = latestColor_;
                c.ts = static_cast<unsigned long long>(f.timestamp * 1e6 + 0.5);
                attachColor(f, c, 1.0);
            }
            count(f);
            return true;
        }
    }

    // Reads the next depth frame of the recording, keeping the colour frames read on the way.
    bool readPlaybackDepth(Frame& out) {
        for (;;) {
            Frame d;
            ColorFrame c;
            unsigned idx = 0;
            const Got got = readAny(opt_.waitMilliseconds, d, c, idx);
            if (got == Got::kTimeout) return false;
            if (got == Got::kColor) {
                maxColorTs_ = std::max(maxColorTs_, c.ts);
                if (!c.bgr.empty()) {
                    colorHistory_.push_back(std::move(c));
                    if (colorHistory_.size() > 2 * kMaxLookahead) colorHistory_.pop_front();
                }
                continue;
            }
            ++depthRead_;
            out = std::move(d);
            return true;
        }
    }

    // Depth frames held while waiting for their colour frame: colour can be recorded
    // several frames after the depth frame of the same time (the Dummy's two stream
    // threads drift apart on a busy machine).
    static constexpr size_t kMaxLookahead = 12;

    // The oldest held depth frame can be paired: a colour frame at or after its time
    // has been read (colour is recorded in time order), or enough depth frames follow.
    bool frontResolved() const {
        const Frame& f = pendingDepth_.front();
        return !hasColor_ || f.status != FrameStatus::kOk || double(maxColorTs_) * 1e-6 >= f.timestamp ||
               pendingDepth_.size() >= kMaxLookahead;
    }

    bool nextPlayback(Frame& f) {
        if (ended_) return false;
        if (read_ >= total_) return (ended_ = true, false);
        // Read ahead (never past the last depth frame: that would poke the player into its
        // next loop) until the oldest held frame's colour has been seen.
        while ((pendingDepth_.empty() || !frontResolved()) && depthRead_ < total_ && !stalled_) {
            Frame d;
            if (!readPlaybackDepth(d)) {
                stalled_ = true;
                stats_.endReason = stalled();
                break;
            }
            pendingDepth_.push_back(std::move(d));
        }
        if (pendingDepth_.empty()) return (ended_ = true, false);
        f = std::move(pendingDepth_.front());
        pendingDepth_.pop_front();
        f.index = read_++;
        if (f.status == FrameStatus::kOk && hasColor_) {
            // The nearest colour frame within 20 ms.
            const ColorFrame* best = nullptr;
            double bestDt = 0.02;
            for (const auto& c : colorHistory_) {
                const double dt = std::abs(double(c.ts) * 1e-6 - f.timestamp);
                if (dt <= bestDt) best = &c, bestDt = dt;
            }
            if (best) attachColor(f, *best, 0.02);
        }
        if (stalled_ && pendingDepth_.empty()) ended_ = true;  // the frames read before the stall are delivered
        if (opt_.realtime) {
            if (!paced_) {
                paced_ = true;
                wallStart_ = Clock::now();
                firstTs_ = f.timestamp;
            } else {
                std::this_thread::sleep_until(wallStart_ + std::chrono::duration_cast<Clock::duration>(
                                                               std::chrono::duration<double>(f.timestamp - firstTs_)));
            }
        }
        count(f);
        return true;
    }

    std::string stalled() const {
        return fileMessage(opt_.uri, "OpenNI2's player delivered no frame for " + std::to_string(opt_.waitMilliseconds) +
                                         " ms after " + std::to_string(depthRead_) + " of " + std::to_string(total_) +
                                         " depth frames");
    }

    // --- opening and closing ------------------------------------------------
    // An .oni file: clear errors for non-.oni / truncated / unfinished files; a
    // repaired temporary copy when OpenNI2's player would drop its frames.
    void checkFile() {
        if (opt_.uri.empty() || !detail::pathExists(opt_.uri)) return;
        const OniFileInfo info = inspectOniFile(opt_.uri);
        if (!info.needsCroppingRepair()) return;
        static std::atomic<int> counter{0};
        repaired_ = (std::filesystem::temp_directory_path() /
                     ("wrinkle-oni-" + std::to_string(::getpid()) + "-" + std::to_string(counter++) + ".oni"))
                        .string();
        try {
            addOniCropping(opt_.uri, repaired_);
        } catch (...) {
            std::error_code ec;
            std::filesystem::remove(repaired_, ec);
            throw;
        }
        stats_.note(fileMessage(opt_.uri, "recorded without the cropping property OpenNI2's player needs; "
                                          "playing a repaired copy (face-track record writes it)"));
    }

    void open() {
        const bool file = !opt_.uri.empty() && detail::pathExists(opt_.uri);
        const std::string playPath = repaired_.empty() ? opt_.uri : repaired_;
        if (!file && opt_.uri.empty()) {
            openni::Array<openni::DeviceInfo> list;
            openni::OpenNI::enumerateDevices(&list);
            if (list.getSize() == 0)
                throw IoError("openni2: no device found (connect a depth sensor, use openni2:Dummy for OpenNI2's test "
                              "device, or play a recording with oni:FILE)");
        }
        const char* uri = opt_.uri.empty() ? openni::ANY_DEVICE : playPath.c_str();
        if (device_.open(uri) != openni::STATUS_OK) {
            const std::string why = detail::openniError();
            if (file) throw IoError(fileMessage(opt_.uri, "cannot open as an OpenNI2 recording: " + why));
            throw IoError("openni2: no device found or device '" + opt_.uri + "' cannot be opened: " + why);
        }
        deviceOpen_ = true;
        uri_ = device_.getDeviceInfo().getUri();
        playback_ = device_.isFile();
        if (!device_.hasSensor(openni::SENSOR_DEPTH)) throw IoError("openni2: " + describeUri() + " has no depth sensor");
        if (depth_.create(device_, openni::SENSOR_DEPTH) != openni::STATUS_OK)
            throw IoError("openni2: " + describeUri() + ": cannot create the depth stream: " + detail::openniError());
        if (!playback_) detail::preferDepthMode(depth_);
        if (playback_) {
            auto* pc = device_.getPlaybackControl();
            // Repeat on, although the file is played once (next() stops after the last depth
            // frame): with repeat off, OpenNI2's player thread spins at the end of the file
            // over its stream list, and destroying a stream then races with it (a SIGSEGV in
            // libOniFile in about 1 of 40 playbacks read to the end). With repeat on it waits
            // for the next poke at the first frame instead, and we never poke again.
            pc->setRepeatEnabled(true);
            pc->setSpeed(-1.0f);  // manual: the player reads one record per poke, so no frame is skipped
            total_ = pc->getNumberOfFrames(depth_);
        }
        if (opt_.color) {
            std::string note;
            hasColor_ = detail::setUpColor(device_, depth_, color_, registered_, note);
            if (!hasColor_) stats_.note("openni2: " + note);
        }
        if (depthGuard_.start() != openni::STATUS_OK)
            throw IoError("openni2: " + describeUri() + ": cannot start the depth stream: " + detail::openniError());
        if (hasColor_ && colorGuard_.start() != openni::STATUS_OK) {
            stats_.note("openni2: the colour stream of " + describeUri() + " does not start (" +
                        detail::openniError() + "): depth only");
            color_.destroy();
            hasColor_ = false;
        }
        if (!playback_) {
            disconnect_.uri = uri_;
            if (openni::OpenNI::addDeviceDisconnectedListener(&disconnect_) == openni::STATUS_OK) listening_ = true;
        }
        stats_.note("openni2: " + describeUri() + ": " + detail::describeMode(depth_.getVideoMode(), "depth") +
                    (hasColor_ ? ", " + detail::describeMode(color_.getVideoMode(), "colour") : std::string(", no colour")) +
                    (registered_ ? ", registered depth->colour" : ""));
        lastDepthAt_ = Clock::now();
    }

    std::string describeUri() const { return playback_ ? opt_.uri : uri_; }

    void close() {
        if (listening_) openni::OpenNI::removeDeviceDisconnectedListener(&disconnect_);
        listening_ = false;
        // Stop both streams and let the drivers' threads end before anything is destroyed.
        colorGuard_.stop();
        depthGuard_.stop();
        color_.destroy();
        depth_.destroy();
        if (deviceOpen_) device_.close();
        deviceOpen_ = false;
        removeRepaired();
    }

    void removeRepaired() {
        if (repaired_.empty()) return;
        std::error_code ec;
        std::filesystem::remove(repaired_, ec);
        repaired_.clear();
    }

    OpenNI2Options opt_;
    openni::Device device_;
    openni::VideoStream depth_, color_;
    detail::StreamGuard depthGuard_, colorGuard_;
    DisconnectWatch disconnect_;
    bool deviceOpen_ = false, hasColor_ = false, playback_ = false, ended_ = false, registered_ = false,
         listening_ = false;
    long long total_ = -1, read_ = 0, depthRead_ = 0;
    unsigned lastIndex_ = 0;
    Clock::time_point lastDepthAt_ = Clock::now();
    std::string uri_, repaired_;
    Intrinsics k_;
    cv::Size kSize_{0, 0};
    ColorFrame latestColor_;
    std::deque<ColorFrame> colorHistory_;
    std::deque<Frame> pendingDepth_;
    unsigned long long maxColorTs_ = 0;
    bool stalled_ = false;
    bool paced_ = false;
    Clock::time_point wallStart_;
    double firstTs_ = 0;
};

}  // namespace

bool openni2Available() { return true; }

std::unique_ptr<FrameSource> openOpenNI2(const OpenNI2Options& options) {
    return std::make_unique<OpenNI2Source>(options);
}

}  // namespace wrinkle
