// face-track run --landmarks (run_landmarks.hpp).
#include "run_landmarks.hpp"

#include <cstdio>

#include "wrinkle/detect/landmarks.hpp"
#include "wrinkle/error.hpp"

namespace wrinkle::cli {

RunLandmarks::RunLandmarks(const std::string& spec, const Rig& rig, bool proceduralFace) : spec_(spec) {
    if (spec == "none" || spec == "off") return;
    if (spec != "auto" && spec != "dlib" && spec.rfind("dlib:", 0) != 0)
        throw InvalidInputError("--landmarks: '" + spec + "' is not auto, dlib, dlib:MODEL or none");
    wanted_ = true;
    if (rig.landmarkVertices.size() != static_cast<size_t>(kNumFaceLandmarks)) {
        const std::string why = "the rig has " + std::to_string(rig.landmarkVertices.size()) + " landmark vertices, not 68";
        if (spec != "auto") throw InvalidInputError("--landmarks " + spec + ": " + why);
        wanted_ = false;
        message_ = "2D landmarks off: " + why + " (depth alone)";
        return;
    }
    if (spec == "auto" && proceduralFace) {
        wanted_ = false;
        message_ = "2D landmarks off: the built-in face is procedural and dlib's points do not fit its landmark "
                   "vertices (--landmarks dlib uses them anyway)";
        return;
    }
    if (spec != "auto") load();  // an explicit choice fails before any frame
}

RunLandmarks::~RunLandmarks() = default;

void RunLandmarks::load() {
    DlibLandmarkOptions o;
    if (spec_.rfind("dlib:", 0) == 0) o.modelPath = spec_.substr(5);
    useDlibTrackingOptions(o);  // 12 of the shape predictor's 15 cascade levels
    auto d = std::make_unique<DlibLandmarkDetector>(o);
    char note[64];
    std::snprintf(note, sizeof note, "model loaded in %.2f s", d->loadSeconds());
    loadNote_ = note;
    landmarker_ = std::make_unique<RgbLandmarker>(std::move(d));
}

void RunLandmarks::annotate(Frame& f, const std::function<void(const std::string&)>& say) {
    if (!message_.empty()) say(message_), message_.clear();
    if (!wanted_ || !f.ok()) return;
    if (!landmarker_) {  // auto, the first usable frame
        if (f.rgb.empty()) {
            wanted_ = false;
            say("frame " + std::to_string(f.index) +
                " has no RGB image: 2D landmarks off (depth alone; --landmarks dlib uses the frames that have one)");
            return;
        }
        try {
            load();
        } catch (const std::exception& e) {
            wanted_ = false;
            say(std::string("2D landmarks off: ") + e.what() + " (depth alone)");
            return;
        }
        say("2D landmarks from each RGB frame: dlib, " + loadNote_ + " (--landmarks none: depth alone)");
    }
    if (!landmarker_->annotate(f) && f.rgb.empty() && !toldNoRgb_) {
        say("frame " + std::to_string(f.index) + " has no RGB image: 2D landmarks off while there is none");
        toldNoRgb_ = true;
    }
}

}  // namespace wrinkle::cli
