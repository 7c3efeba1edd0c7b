// Shared OpenNI2 plumbing: reference-counted initialization, stream start/stop
// that outlives the drivers' own threads, intrinsics from the field of view.
// Compiled only when CMake found OpenNI2 (WRINKLE_HAVE_OPENNI2).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <opencv2/imgproc.hpp>
#include <thread>

#include "detail_openni2.hpp"
#include "wrinkle/error.hpp"

namespace wrinkle::detail {
namespace {

constexpr double kDegPerRad = 57.29577951308232;
std::mutex gMutex;
bool gInitialized = false;
int gUsers = 0;

bool anyAlive(const std::set<int>& threads) {
    if (threads.empty()) return false;
    const std::set<int> now = processThreads();
    for (int t : threads)
        if (now.count(t)) return true;
    return false;
}

}  // namespace

std::string openniError() {
    std::string out;
    for (const char* c = openni::OpenNI::getExtendedError(); c && *c; ++c) {
        const bool space = *c == '\n' || *c == '\t' || *c == '\r' || *c == ' ';
        if (space) {
            if (!out.empty() && out.back() != ' ') out += ' ';
        } else {
            out += *c;
        }
    }
    while (!out.empty() && out.back() == ' ') out.pop_back();
    return out.empty() ? "no reason given" : out;
}

std::set<int> processThreads() {
    std::set<int> out;
    std::error_code ec;
    for (std::filesystem::directory_iterator it("/proc/self/task", ec), end; !ec && it != end; it.increment(ec)) {
        const std::string n = it->path().filename().string();
        char* tail = nullptr;
        const long id = std::strtol(n.c_str(), &tail, 10);
        if (tail && *tail == '\0') out.insert(static_cast<int>(id));
    }
    return out;
}

void acquireOpenNI() {
    std::lock_guard<std::mutex> lock(gMutex);
    if (!gInitialized) {
        if (openni::OpenNI::initialize() != openni::STATUS_OK)
            throw IoError(std::string("openni2: initialization failed: ") + openniError() +
                          " (drivers are loaded from the OpenNI2/Drivers folder beside libOpenNI2, "
                          "or the [Drivers] Repository of OpenNI.ini; Debian: install libopenni2-0)");
        gInitialized = true;
    }
    ++gUsers;
}

void releaseOpenNI() {
    // Never OpenNI::shutdown(): see the header.
    std::lock_guard<std::mutex> lock(gMutex);
    --gUsers;
}

openni::Status StreamGuard::start() {
    if (started_) return openni::STATUS_OK;
    const std::set<int> before = processThreads();
    const openni::Status rc = stream_.start();
    const std::set<int> after = processThreads();
    threads_.clear();
    for (int t : after)
        if (!before.count(t)) threads_.insert(t);
    startedAt_ = std::chrono::steady_clock::now();
    started_ = rc == openni::STATUS_OK;
    return rc;
}

bool StreamGuard::stop(int waitMs) {
    if (!started_) return !anyAlive(threads_);
    // A stop() before the driver's thread has first run is lost (see the header).
    const auto minRun = startedAt_ + std::chrono::milliseconds(100);
    if (std::chrono::steady_clock::now() < minRun) std::this_thread::sleep_until(minRun);
    stream_.stop();
    started_ = false;
    static const bool canSeeThreads = !processThreads().empty();
    if (!canSeeThreads) {
        // No /proc: give a thread like the Dummy's three of its 33 ms periods to notice.
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
        return true;
    }
    const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(waitMs);
    while (anyAlive(threads_) && std::chrono::steady_clock::now() < end)
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
    // Drivers that join their threads in destroy() (not the Dummy) land here after the wait.
    if (anyAlive(threads_)) return false;
    threads_.clear();
    return true;
}

Intrinsics intrinsicsFromFov(const openni::VideoStream& s, int w, int h, std::string* note) {
    Intrinsics k;
    k.width = w;
    k.height = h;
    const double hfov = s.getHorizontalFieldOfView(), vfov = s.getVerticalFieldOfView();
    const bool haveH = std::isfinite(hfov) && hfov > 0.1 && hfov < 3.0;
    const bool haveV = std::isfinite(vfov) && vfov > 0.1 && vfov < 3.0;
    k.fx = haveH ? 0.5 * w / std::tan(0.5 * hfov) : 525.0 * w / 640.0;
    k.fy = haveV ? 0.5 * h / std::tan(0.5 * vfov) : k.fx;
    if (!haveV && haveH) k.fy = k.fx;
    k.cx = 0.5 * (w - 1);
    k.cy = 0.5 * (h - 1);
    if (note) {
        char buf[200];
        if (haveH)
            std::snprintf(buf, sizeof buf, "intrinsics from the device's field of view (%.1f x %.1f deg): fx %.1f, fy %.1f",
                          hfov * kDegPerRad, vfov * kDegPerRad, k.fx, k.fy);
        else
            std::snprintf(buf, sizeof buf,
                          "the device reports no field of view: Kinect-like intrinsics fx = fy = %.1f (525 at 640 px)", k.fx);
        *note = buf;
    }
    return k;
}

bool copyDepthFrame(const openni::VideoFrameRef& ref, Frame& f) {
    const int w = ref.getWidth(), h = ref.getHeight(), stride = ref.getStrideInBytes();
    const auto fmt = ref.getVideoMode().getPixelFormat();
    const void* data = ref.getData();
    f.timestamp = static_cast<double>(ref.getTimestamp()) * 1e-6;
    const bool depthFormat = fmt == openni::PIXEL_FORMAT_DEPTH_1_MM || fmt == openni::PIXEL_FORMAT_DEPTH_100_UM;
    if (!depthFormat || w <= 0 || h <= 0 || !data || stride < 2 * w || ref.getDataSize() < stride * h) {
        f.status = FrameStatus::kCorrupt;
        f.message = "openni2: depth frame " + std::to_string(w) + "x" + std::to_string(h) + ", pixel format " +
                    std::to_string(int(fmt)) + ", " + std::to_string(ref.getDataSize()) + " bytes (stride " +
                    std::to_string(stride) + ") is not a 16-bit depth image";
        f.depth.release();
        return false;
    }
    const double scale = fmt == openni::PIXEL_FORMAT_DEPTH_100_UM ? 1e-4 : 1e-3;
    const cv::Mat raw(h, w, CV_16U, const_cast<void*>(data), static_cast<size_t>(stride));
    raw.convertTo(f.depth, CV_32F, scale);
    return true;
}

bool copyColorFrame(const openni::VideoFrameRef& ref, cv::Mat& bgr, std::string& why) {
    const int w = ref.getWidth(), h = ref.getHeight(), stride = ref.getStrideInBytes();
    const auto fmt = ref.getVideoMode().getPixelFormat();
    bgr.release();
    if (fmt != openni::PIXEL_FORMAT_RGB888) {
        why = "colour pixel format " + std::to_string(int(fmt)) + " is not RGB888";
        return false;
    }
    if (w <= 0 || h <= 0 || !ref.getData() || stride < 3 * w || ref.getDataSize() < stride * h) {
        why = "colour frames of " + std::to_string(w) + "x" + std::to_string(h) + " with " +
              std::to_string(ref.getDataSize()) + " bytes are inconsistent";
        return false;
    }
    const cv::Mat rgb(h, w, CV_8UC3, const_cast<void*>(ref.getData()), static_cast<size_t>(stride));
    cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
    return true;
}

void preferDepthMode(openni::VideoStream& depth) {
    const auto& modes = depth.getSensorInfo().getSupportedVideoModes();
    for (int i = 0; i < modes.getSize(); ++i)
        if (modes[i].getResolutionX() == 640 && modes[i].getResolutionY() == 480 && modes[i].getFps() == 30 &&
            modes[i].getPixelFormat() == openni::PIXEL_FORMAT_DEPTH_1_MM) {
            depth.setVideoMode(modes[i]);
            return;
        }
}

bool setUpColor(openni::Device& device, openni::VideoStream& depth, openni::VideoStream& color, bool& registered,
                std::string& note) {
    registered = false;
    const std::string name = device.isFile() ? "the recording" : std::string(device.getDeviceInfo().getUri());
    if (!device.hasSensor(openni::SENSOR_COLOR)) {
        note = name + " has no colour stream: depth only";
        return false;
    }
    if (color.create(device, openni::SENSOR_COLOR) != openni::STATUS_OK) {
        note = "the colour stream of " + name + " cannot be created (" + openniError() +
               "): depth only";
        return false;
    }
    if (device.isFile()) return true;
    const openni::VideoMode dm = depth.getVideoMode();
    const auto& modes = color.getSensorInfo().getSupportedVideoModes();
    for (int i = 0; i < modes.getSize(); ++i)
        if (modes[i].getPixelFormat() == openni::PIXEL_FORMAT_RGB888 && modes[i].getResolutionX() == dm.getResolutionX() &&
            modes[i].getResolutionY() == dm.getResolutionY()) {
            color.setVideoMode(modes[i]);
            break;
        }
    if (device.isImageRegistrationModeSupported(openni::IMAGE_REGISTRATION_DEPTH_TO_COLOR) &&
        device.setImageRegistrationMode(openni::IMAGE_REGISTRATION_DEPTH_TO_COLOR) == openni::STATUS_OK)
        registered = true;
    device.setDepthColorSyncEnabled(true);  // not every driver supports it; frames are paired by time anyway
    return true;
}

std::string describeMode(const openni::VideoMode& m, const char* what) {
    const char* fmt = "";
    switch (m.getPixelFormat()) {
        case openni::PIXEL_FORMAT_DEPTH_1_MM: fmt = " 1 mm"; break;
        case openni::PIXEL_FORMAT_DEPTH_100_UM: fmt = " 100 um"; break;
        case openni::PIXEL_FORMAT_RGB888: fmt = " RGB888"; break;
        case openni::PIXEL_FORMAT_YUV422: fmt = " YUV422"; break;
        case openni::PIXEL_FORMAT_JPEG: fmt = " JPEG"; break;
        default: fmt = " (other format)"; break;
    }
    return std::to_string(m.getResolutionX()) + "x" + std::to_string(m.getResolutionY()) + " " + what + fmt + " @ " +
           std::to_string(m.getFps()) + " fps";
}

}  // namespace wrinkle::detail
