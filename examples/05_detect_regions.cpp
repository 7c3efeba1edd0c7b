// Example 5: salient wrinkle region detection (paper 3.2) on a rendered face.
// The repository's ICT-FaceKit face (data/ict_face.wfm) with ground-truth wrinkles
// (raised brows deepen the forehead lines) is rendered as a 720x960 portrait photo;
// landmarks come from the mesh's landmark vertices. Prints the regions and the share of true furrow pixels they cover.
// Usage: example_05_detect_regions [OUT_DIR]
#include <iostream>
#include <opencv2/imgproc.hpp>

#include "wrinkle/detect/wrinkle_regions.hpp"
#include "wrinkle/facelab/capture_scene.hpp"
#include "wrinkle/facelab/evaluation.hpp"
#include "wrinkle/io/atomic_file.hpp"
#include "wrinkle/io/image_io.hpp"
#include "wrinkle/model/default_data.hpp"

int main(int argc, char** argv) {
    const std::string out = argc > 1 ? argv[1] : ".";
    wrinkle::ensureDirectory(out);
    const wrinkle::Rig rig = wrinkle::loadDefaultFaceModel().rig;
    Eigen::VectorXd w = Eigen::VectorXd::Zero(rig.numShapes());
    for (const char* name : {"browInnerUp_L", "browInnerUp_R"}) w[rig.find(name)] = 0.8;
    for (const char* name : {"browOuterUp_L", "browOuterUp_R"}) w[rig.find(name)] = 0.6;

    wrinkle::CaptureOptions co;
    co.intrinsics = {1400, 1400, 359.5, 479.5, 720, 960};  // about 2.8 px per mm at 0.5 m
    co.wrinkles = std::make_shared<const wrinkle::WrinkleField>(
        wrinkle::generateWrinkleField(rig.neutral, rig.landmarkVertices));
    co.wrinkleRestAmplitude = 0.6;
    co.rgb.exposure = 0.7;
    const wrinkle::CaptureFrame fr = wrinkle::renderCapture(rig, w, wrinkle::frontalHeadPose(rig, 0.5), co);

    const wrinkle::FaceLandmarks lm =  // camera-space vertices (metres) through the identity pose
        wrinkle::projectMeshLandmarks(fr.cameraVertices, rig.landmarkVertices, wrinkle::Camera{fr.intrinsics, wrinkle::Pose::Identity()});
    wrinkle::DetectOptions dopt;
    cv::erode(fr.clean.mask, dopt.excludeMask, cv::getStructuringElement(cv::MORPH_ELLIPSE, {9, 9}));
    dopt.excludeMask = dopt.excludeMask == 0;  // the mesh's cut edges are not wrinkles
    const wrinkle::DetectResult r = wrinkle::detectWrinkleRegions(fr.rgb, lm, dopt);

    // Ground truth: the true wrinkle height at every pixel; furrows deeper than 0.1 mm.
    const cv::Mat truth = wrinkle::heightInImage(rig.neutral, fr.clean, wrinkle::captureWrinkleHeight(rig, w, co));
    cv::Mat boxes = cv::Mat::zeros(truth.size(), CV_8U), overlay = fr.rgb.clone();
    for (const auto& g : r.regions) {
        boxes(g.box).setTo(255);
        cv::rectangle(overlay, g.box, cv::Scalar(0, 0, 255), 2);
    }
    const auto inBoxes = wrinkle::compareHeights(cv::Mat::zeros(truth.size(), CV_32F), truth, boxes, 0.1);
    const auto inMask = wrinkle::compareHeights(cv::Mat::zeros(truth.size(), CV_32F), truth, r.wrinkleMask, 0.1);
    wrinkle::writeImage(out + "/05_regions.png", overlay);
    std::cout << r.report() << "\ntrue furrow pixels (deeper than 0.1 mm): " << inBoxes.furrowPixels << "; inside the "
              << r.regions.size() << " region boxes: " << 100 * inBoxes.furrowCoverage
              << " %; inside the wrinkle neighbourhood mask: " << 100 * inMask.furrowCoverage << " %\n";
    return !r.regions.empty() && inBoxes.furrowCoverage > 0.3 ? 0 : 1;
}
