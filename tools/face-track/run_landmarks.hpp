// face-track run --landmarks: where the frames' 2D landmarks come from (paper 4.1, "2D
// sparse features detected from RGB images"; track/rgb_landmarks.hpp), kept out of main.cpp.
//   auto (the default): dlib when the frames have RGB, the rig has 68 landmark vertices, is
//       not the procedural built-in face (dlib's points do not fit its landmark vertices: weight
//       error 0.051 -> 0.060 on a 60-frame face-lab sequence) and dlib's model loads; otherwise
//       off with a one-line message saying why, and the run goes on with depth alone.
//   dlib | dlib:MODEL: required (a missing model or a rig without 68 landmark vertices is an
//       error before any frame; frames without RGB are tracked on depth, with a message).
//   none (or off): depth alone.
#pragma once

#include <functional>
#include <memory>
#include <string>

#include "wrinkle/capture/frame.hpp"
#include "wrinkle/rig.hpp"
#include "wrinkle/track/rgb_landmarks.hpp"

namespace wrinkle::cli {

class RunLandmarks {
public:
    /// Throws InvalidInputError for an unknown spec or (dlib) a rig without 68 landmark
    /// vertices, IoError when dlib's model is missing (dlib, dlib:MODEL). `proceduralFace`:
    /// the rig is the built-in face (auto leaves landmarks off).
    RunLandmarks(const std::string& spec, const Rig& rig, bool proceduralFace);
    ~RunLandmarks();
    /// Whether frames may get landmarks (then the tracker gets the landmark term's options;
    /// frames without landmarks are tracked on depth alone, exactly as with none).
    bool mayHaveLandmarks() const { return wanted_; }
    /// Sets f.landmarks when it can (auto decides on the first usable frame: loads the
    /// detector if it has RGB). `say` gets one-line messages (landmarks on or off, and why).
    void annotate(Frame& f, const std::function<void(const std::string&)>& say);
    /// The detector's counters, or null when no detector ran.
    const RgbLandmarker* landmarker() const { return landmarker_.get(); }

private:
    void load();
    std::string spec_, message_, loadNote_;
    bool wanted_ = false, toldNoRgb_ = false;
    std::unique_ptr<RgbLandmarker> landmarker_;
};

}  // namespace wrinkle::cli
