// recordOni: OpenNI2's Recorder attached to the device's streams, then the file
// made playable and checked (capture/oni_recorder.hpp). Compiled only with OpenNI2.
//
// Order matters: the recorder is started (its thread must have taken the start
// message) before the streams, so the first recorded frame is the first frame
// read; it is stopped right after the last frame read, then the streams are
// stopped with their driver threads gone (detail::StreamGuard), then the recorder
// is destroyed, which writes the seek tables and the end record.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <thread>
#include <unistd.h>

#include "detail/fs_query.hpp"
#include "detail_openni2.hpp"
#include "wrinkle/capture/frame_sources.hpp"
#include "wrinkle/capture/oni_file.hpp"
#include "wrinkle/capture/oni_recorder.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/io/atomic_file.hpp"

namespace wrinkle {
namespace {

using Clock = std::chrono::steady_clock;

struct OpenNIUser {
    OpenNIUser() { detail::acquireOpenNI(); }
    ~OpenNIUser() { detail::releaseOpenNI(); }
    OpenNIUser(const OpenNIUser&) = delete;
    OpenNIUser& operator=(const OpenNIUser&) = delete;
};

struct RemoveOnExit {
    std::string path;
    ~RemoveOnExit() {
        std::error_code ec;
        if (!path.empty()) std::filesystem::remove(path, ec);
    }
};

// The device, its streams and the recorder, closed in the order the drivers survive.
struct Session {
    openni::Device device;
    openni::VideoStream depth, color;
    openni::Recorder recorder;
    detail::StreamGuard depthGuard{depth}, colorGuard{color};
    ~Session() {
        recorder.stop();
        colorGuard.stop();
        depthGuard.stop();
        recorder.destroy();  // writes the seek tables and the end record
        color.destroy();
        depth.destroy();
        device.close();
    }
};

// Records into `raw` (an .oni as OpenNI2's recorder writes it); fills `r`.
void recordRaw(const std::string& file, const std::string& raw, const OniRecordOptions& o, OniRecordResult& r) {
    OpenNIUser user;
    Session s;
    openni::Device& device = s.device;
    openni::VideoStream &depth = s.depth, &color = s.color;
    if (o.uri.empty()) {
        openni::Array<openni::DeviceInfo> list;
        openni::OpenNI::enumerateDevices(&list);
        if (list.getSize() == 0)
            throw IoError("openni2: no device found to record (connect a depth sensor, or use --source openni2:Dummy)");
    }
    if (device.open(o.uri.empty() ? openni::ANY_DEVICE : o.uri.c_str()) != openni::STATUS_OK)
        throw IoError("openni2: no device found or device '" + o.uri +
                      "' cannot be opened: " + detail::openniError());
    if (device.isFile())
        throw InvalidInputError("openni2: '" + o.uri + "' is a recording; record from a device (openni2[:URI])");
    r.uri = device.getDeviceInfo().getUri();
    if (!device.hasSensor(openni::SENSOR_DEPTH) || depth.create(device, openni::SENSOR_DEPTH) != openni::STATUS_OK)
        throw IoError("openni2: " + r.uri + ": no depth stream to record: " + detail::openniError());
    detail::preferDepthMode(depth);
    bool hasColor = false;
    std::string colorNote;
    if (o.color) hasColor = detail::setUpColor(device, depth, color, r.registered, colorNote);

    openni::Recorder& recorder = s.recorder;
    if (recorder.create(raw.c_str()) != openni::STATUS_OK)
        throw IoError(fileMessage(file, std::string("cannot create the recording: ") + detail::openniError()));
    if (recorder.attach(depth, false) != openni::STATUS_OK)
        throw IoError(fileMessage(file, std::string("cannot record the depth stream: ") + detail::openniError()));
    if (hasColor && recorder.attach(color, false) != openni::STATUS_OK) hasColor = false;  // depth only
    recorder.start();
    std::this_thread::sleep_for(std::chrono::milliseconds(100));  // the recorder's thread takes the start message

    detail::StreamGuard &depthGuard = s.depthGuard, &colorGuard = s.colorGuard;
    if (depthGuard.start() != openni::STATUS_OK)
        throw IoError("openni2: " + r.uri + ": cannot start the depth stream: " + detail::openniError());
    if (hasColor && colorGuard.start() != openni::STATUS_OK) hasColor = false;

    const auto t0 = Clock::now();
    auto lastDepth = t0;
    cv::Mat latestColor;
    unsigned long long latestColorTs = 0;
    for (;;) {
        if (o.maxFrames >= 0 && r.framesSeen >= o.maxFrames) {
            r.stoppedBy = "frames";
            break;
        }
        const double elapsed = std::chrono::duration<double>(Clock::now() - t0).count();
        if (o.maxSeconds >= 0 && elapsed >= o.maxSeconds) {
            r.stoppedBy = "seconds";
            break;
        }
        if (o.stopRequested && o.stopRequested()) {
            r.stoppedBy = "stop request";
            break;
        }
        if (Clock::now() - lastDepth > std::chrono::milliseconds(o.lostAfterMilliseconds)) {
            r.stoppedBy = "no depth frame for " + std::to_string(o.lostAfterMilliseconds) + " ms (device disconnected?)";
            break;
        }
        openni::VideoStream* streams[2] = {&depth, &color};
        int ready = -1;
        if (openni::OpenNI::waitForAnyStream(streams, hasColor ? 2 : 1, &ready, 100) != openni::STATUS_OK) continue;
        openni::VideoFrameRef ref;
        if (streams[ready]->readFrame(&ref) != openni::STATUS_OK || !ref.isValid()) continue;
        if (ready == 1) {
            std::string why;
            if (detail::copyColorFrame(ref, latestColor, why)) latestColorTs = ref.getTimestamp();
            continue;
        }
        lastDepth = Clock::now();
        ++r.framesSeen;
        if (o.onFrame) {
            Frame f;
            f.index = r.framesSeen - 1;
            if (detail::copyDepthFrame(ref, f)) {
                f.intrinsics = detail::intrinsicsFromFov(r.registered ? color : depth, f.depth.cols, f.depth.rows, nullptr);
                if (!latestColor.empty() && latestColor.size() == f.depth.size() &&
                    std::abs(double(latestColorTs) * 1e-6 - f.timestamp) <= 0.1)
                    f.rgb = latestColor;
            }
            o.onFrame(f);
        }
    }
    recorder.stop();  // right after the last frame read: the next one is not recorded
    r.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    (void)colorNote;
}  // ~Session stops the streams, finishes the file and closes the device

}  // namespace

OniRecordResult recordOni(const std::string& file, const OniRecordOptions& options) {
    if (file.empty()) throw InvalidInputError("record: no output file given");
    const std::filesystem::path target(file);
    if (detail::isDirectory(target)) throw IoError(fileMessage(file, "is a folder"));
    const std::filesystem::path dir = target.has_parent_path() ? target.parent_path() : std::filesystem::path(".");
    if (!detail::isDirectory(dir)) throw IoError(fileMessage(file, "its folder does not exist"));
    OniRecordResult r;
    r.file = file;
    writeAtomically(file, [&](const std::string& tmp) {
        RemoveOnExit raw{(dir / ("." + target.stem().string() + ".raw" + std::to_string(::getpid()) + ".oni")).string()};
        recordRaw(file, raw.path, options, r);
        if (r.framesSeen == 0)
            throw IoError("openni2: " + (r.uri.empty() ? options.uri : r.uri) + " delivered no depth frame (" +
                          r.stoppedBy + "): nothing recorded");
        addOniCropping(raw.path, tmp);  // OpenNI2's player needs it for devices that do not report it
        const OniFileInfo info = inspectOniFile(tmp);
        r.depthFrames = info.frames("depth");
        r.colorFrames = info.frames("color");
    });
    // Sizes as a reader sees them (also checks that the finished file plays).
    OpenNI2Options po;
    po.uri = file;
    auto src = openOpenNI2(po);
    Frame f;
    for (int i = 0; i < 30 && (r.colorWidth == 0 || r.depthWidth == 0) && src->next(f); ++i) {
        if (f.ok()) r.depthWidth = f.depth.cols, r.depthHeight = f.depth.rows;
        if (!f.rgb.empty()) r.colorWidth = f.rgb.cols, r.colorHeight = f.rgb.rows;
        if (r.colorFrames == 0 && r.depthWidth > 0) break;
    }
    return r;
}

}  // namespace wrinkle
