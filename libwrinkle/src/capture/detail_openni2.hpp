// Private helpers of the OpenNI2 source and recorder (openni2_*.cpp only).
//
// Stream shutdown. OpenNI2's Dummy driver (libDummyDevice, shipped with Debian's
// libopenni2-0) starts one thread per stream in start() and never joins it:
// stop() only clears a flag the thread reads after its 33 ms sleep, and the
// stream object is deleted by destroy(). Destroying a stream right after
// stopping it, or calling OpenNI::shutdown() (which unloads the driver library)
// while that thread still sleeps, let the thread run freed memory or unmapped
// code: the SIGSEGV of `face-track run --source openni2:Dummy` (issue 20, seen
// under gdb in a thread of libDummyDevice after shutdown). The thread also sets
// its own "running" flag when it first runs, so a stop() that comes before that
// is lost. StreamGuard therefore (1) notes the threads a start() created, (2)
// never stops a stream within 100 ms of starting it, and (3) after stop() waits
// until those threads have exited before the stream is destroyed.
//
// OpenNI is initialized once per process and never shut down: besides the
// unloading above, a shutdown + initialize after an .oni playback makes the next
// recording crash in a thread of OpenNI2's core (reproduced with a 30-line
// program on Debian 12's 2.2.0.33). The process exit ends the drivers' threads.
#pragma once

#include <OpenNI.h>

#include <chrono>
#include <set>
#include <string>

#include "wrinkle/camera.hpp"
#include "wrinkle/capture/frame.hpp"

namespace wrinkle::detail {

/// OpenNI::initialize on first use (never shut down, see above); the count of users
/// is kept for symmetry. Throws IoError when initialization fails (with OpenNI's
/// message and where it looks for drivers).
void acquireOpenNI();
void releaseOpenNI();

/// OpenNI::getExtendedError() on one line (OpenNI2 puts tabs and newlines in it).
std::string openniError();

/// Thread ids of this process (Linux /proc/self/task; empty elsewhere).
std::set<int> processThreads();

/// Starts and stops one stream so that the driver's threads end before the stream
/// is destroyed (see the file comment).
class StreamGuard {
public:
    explicit StreamGuard(openni::VideoStream& s) : stream_(s) {}
    StreamGuard(const StreamGuard&) = delete;
    StreamGuard& operator=(const StreamGuard&) = delete;
    ~StreamGuard() { stop(); }
    /// stream.start(); notes the threads it created.
    openni::Status start();
    /// stop() then waits (up to `waitMs`) for the threads start() created to exit.
    /// Returns false when some are still running (drivers that join them in destroy()).
    bool stop(int waitMs = 1000);
    bool started() const { return started_; }

private:
    openni::VideoStream& stream_;
    std::set<int> threads_;
    std::chrono::steady_clock::time_point startedAt_;
    bool started_ = false;
};

/// Intrinsics of a `w` x `h` image from the stream's field of view; when the
/// device reports none, Kinect-like ones (fx = fy = 525 w / 640) and `note` says so.
Intrinsics intrinsicsFromFov(const openni::VideoStream& s, int w, int h, std::string* note);

/// Copies a depth frame into f.depth (metres, CV_32F) and f.timestamp (s). Returns
/// false with f.status = kCorrupt and f.message when it is not a 16-bit depth image
/// of consistent size.
bool copyDepthFrame(const openni::VideoFrameRef& ref, Frame& f);

/// Copies an RGB888 frame as BGR into `bgr`; false with `why` when it cannot.
bool copyColorFrame(const openni::VideoFrameRef& ref, cv::Mat& bgr, std::string& why);

/// Live devices: 640x480 depth at 30 fps in millimetres when offered (else the current mode).
void preferDepthMode(openni::VideoStream& depth);

/// Creates the colour stream of a live device or recording: RGB888 at the depth
/// resolution when offered, registration depth->colour and depth/colour sync
/// where supported (live only). Returns false with `note` when there is no usable
/// colour stream (depth only); `registered` says whether registration is on.
bool setUpColor(openni::Device& device, openni::VideoStream& depth, openni::VideoStream& color, bool& registered,
                std::string& note);

/// "320x240 depth 1 mm @ 30 fps"
std::string describeMode(const openni::VideoMode& m, const char* what);

}  // namespace wrinkle::detail
