// Example 8: real-time blendshape tracking (paper 4.1, Eq. 2-3) of a rendered
// RGB-D performance. The face lab plays a smooth random performance of the
// built-in face (four expressions moving, head swaying, Kinect depth noise); each
// frame goes through the tracker: rigid ICP, then NNLS blendshape weights. Prints
// the weight and head-pose errors against the known performance.
// Usage: example_08_track_sequence
#include <iostream>

#include "wrinkle/facelab/builtin_face.hpp"
#include "wrinkle/facelab/capture_sequence.hpp"
#include "wrinkle/facelab/evaluation.hpp"
#include "wrinkle/track/tracker.hpp"

int main() {
    wrinkle::FaceLabOptions fo;
    fo.columns = 121;
    fo.rows = 101;
    const wrinkle::Rig rig = wrinkle::builtinFace(fo);
    wrinkle::TrajectoryOptions to;
    to.frames = 40;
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
    return e.frames > to.frames / 2 && e.meanAbsWeight < 0.5 * e.baselineMeanAbsWeight ? 0 : 1;
}
