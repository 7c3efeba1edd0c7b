// Example 8: real-time blendshape tracking (paper 4.1, Eq. 2-3) of a rendered
// RGB-D performance. The face lab plays a smooth random performance of the
// repository's ICT-FaceKit face (data/ict_face.wfm; four of its 55 expressions
// moving, head swaying, Kinect depth noise); each frame goes through the tracker: rigid ICP, then NNLS blendshape weights. Prints
// the weight and head-pose errors against the known performance.
// Usage: example_08_track_sequence
#include <iostream>

#include "wrinkle/facelab/capture_sequence.hpp"
#include "wrinkle/facelab/evaluation.hpp"
#include "wrinkle/model/default_data.hpp"
#include "wrinkle/track/tracker.hpp"

int main() {
    const wrinkle::Rig rig = wrinkle::loadDefaultFaceModel().rig;
    wrinkle::TrajectoryOptions to;
    to.frames = 40;
    // Mouth and jaw shapes: at Kinect resolution and 0.7 m the tracker follows them well; the
    // ICT brow shapes (a few mm of motion) it does not (mean |error| 0.27-0.35 in this setup).
    to.shapes = {"jawOpen", "mouthSmile_L", "mouthSmile_R", "mouthPucker"};
    const wrinkle::Trajectory perf = wrinkle::makeTrajectory(rig, to);

    wrinkle::Tracker tracker(rig);
    wrinkle::WeightTrack tracked, truth;
    tracked.names = truth.names = rig.names;
    tracked.weights.resize(to.frames, rig.numShapes());
    truth.weights.resize(to.frames, rig.numShapes());
    double ms = 0;
    for (int i = 0; i < to.frames; ++i) {
        const wrinkle::CaptureFrame c = wrinkle::renderCapture(rig, perf.weights[i], perf.headPoses[i], {}, 1 + i);
        wrinkle::Frame f;
        f.rgb = c.rgb;
        f.depth = c.depth;
        f.timestamp = perf.timestamps[i];
        f.index = i;
        f.intrinsics = c.intrinsics;
        const wrinkle::TrackResult r = tracker.track(f);
        ms += r.timings.total;
        tracked.timestamps.push_back(f.timestamp);
        tracked.weights.row(i) = r.weights.transpose();
        tracked.poses.push_back(r.pose);
        tracked.status.push_back(wrinkle::trackStatusString(r.status));
        truth.timestamps.push_back(f.timestamp);
        truth.weights.row(i) = perf.weights[i].transpose();
        truth.poses.push_back(perf.headPoses[i]);
    }
    const wrinkle::TrackComparison e = wrinkle::compareTracks(tracked, truth);
    std::cout << "tracked " << to.frames << " frames of a " << rig.numVertices() << "-vertex rig, " << ms / to.frames
              << " ms per frame\n" << e.report() << "\n";
    // The shapes that move: tracked error against a face that never moves (weight 0).
    double err = 0, still = 0;
    for (const std::string& name : to.shapes) {
        const int k = rig.find(name);
        double shapeErr = 0;
        for (const auto& [n, v] : e.perShapeMeanAbs)
            if (n == name) shapeErr = v;
        const double shapeStill = truth.weights.col(k).cwiseAbs().mean();
        std::cout << "  " << name << ": mean |error| " << shapeErr << " (a still face: " << shapeStill << ")\n";
        err += shapeErr;
        still += shapeStill;
    }
    return e.frames > to.frames / 2 && e.meanAbsWeight < e.baselineMeanAbsWeight && err < 0.25 * still ? 0 : 1;
}
