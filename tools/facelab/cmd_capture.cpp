// facelab capture: synthetic RGB-D frames of a rig (one frame, a TUM sequence, or scan sets).
#include <iostream>
#include <sstream>

#include "cli_common.hpp"
#include "commands.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/facelab/capture_sequence.hpp"
#include "wrinkle/facelab/evaluation.hpp"
#include "wrinkle/facelab/wrinkle_field.hpp"
#include "wrinkle/io/atomic_file.hpp"
#include "wrinkle/io/image_io.hpp"
#include "wrinkle/io/json_io.hpp"
#include "wrinkle/io/mesh_io.hpp"

namespace wrinkle::cli {

namespace {

Eigen::VectorXd parseWeights(const Rig& rig, const std::string& text) {
    Eigen::VectorXd w = Eigen::VectorXd::Zero(rig.numShapes());
    std::stringstream ss(text);
    std::string item;
    while (std::getline(ss, item, ',')) {
        if (item.empty()) continue;
        const auto eq = item.find('=');
        const std::string name = item.substr(0, eq);
        const int k = rig.find(name);
        if (k < 0) throw InvalidInputError("--weights: the rig has no shape '" + name + "'");
        try {
            w[k] = eq == std::string::npos ? 1.0 : std::stod(item.substr(eq + 1));
        } catch (const std::exception&) {
            throw InvalidInputError("--weights: bad number in '" + item + "'");
        }
    }
    return w;
}

std::vector<std::string> splitList(const std::string& text) {
    std::vector<std::string> out;
    std::stringstream ss(text);
    std::string item;
    while (std::getline(ss, item, ','))
        if (!item.empty()) out.push_back(item);
    return out;
}

}  // namespace

void addCaptureCommand(CLI::App& app, int& exitCode) {
    auto* cmd = app.add_subcommand(
        "capture", "render Kinect-like RGB-D: one frame (rgb.png, depth.png, frame.json, and for wrinkle-synth run "
                   "camera.json, mesh.obj, landmark_vertices.json, true_height.exr with --wrinkles), a TUM sequence "
                   "or expression scan sets");
    struct Args {
        std::string rig = "builtin", out, mode = "frame", weights, trajectory = "smooth", expressions = "neutral,smile",
                    shapes;
        double yaw = 0, pitch = 0, roll = 0, distance = 0.7, focal = 0;
        int frames = 30, width = 0, height = 0;
        bool noNoise = false, wrinkles = false;
        std::uint64_t seed = 1;
    };
    auto a = std::make_shared<Args>();
    cmd->add_option("--rig", a->rig, "builtin, ict, or an ICT-FaceKit folder")->capture_default_str();
    cmd->add_option("-o,--out", a->out, "output folder")->required();
    cmd->add_option("--mode", a->mode, "frame, sequence or scans")->check(CLI::IsMember({"frame", "sequence", "scans"}))
        ->capture_default_str();
    cmd->add_option("--weights", a->weights, "frame: name=value,... (e.g. smile=0.8,mouthOpen=0.3)");
    cmd->add_option("--yaw", a->yaw, "frame: degrees")->capture_default_str();
    cmd->add_option("--pitch", a->pitch, "frame: degrees")->capture_default_str();
    cmd->add_option("--roll", a->roll, "frame: degrees")->capture_default_str();
    cmd->add_option("--distance", a->distance, "head distance, metres")->capture_default_str();
    cmd->add_option("--width", a->width, "image width, px (0 = Kinect 640)")->capture_default_str();
    cmd->add_option("--height", a->height, "image height, px (0 = Kinect 480)")->capture_default_str();
    cmd->add_option("--focal", a->focal, "focal length, px (0 = Kinect 525); principal point at the image centre")
        ->capture_default_str();
    cmd->add_option("--frames", a->frames, "sequence: frame count")->capture_default_str();
    cmd->add_option("--shapes", a->shapes, "sequence: comma-separated shapes that move (default: 4 random ones)");
    cmd->add_option("--trajectory", a->trajectory, "sequence: smooth or sweep")->check(CLI::IsMember({"smooth", "sweep"}))
        ->capture_default_str();
    cmd->add_option("--expressions", a->expressions, "scans: comma-separated names (neutral allowed)")->capture_default_str();
    cmd->add_flag("--no-noise", a->noNoise, "clean depth and colour");
    cmd->add_flag("--wrinkles", a->wrinkles, "shade ground-truth wrinkles (per-pixel, from a generated wrinkle field)");
    cmd->add_option("--seed", a->seed)->capture_default_str();
    cmd->callback([a, &exitCode] {
        const Rig rig = loadRigSpec(a->rig);
        CaptureOptions co;
        co.depthNoise = co.rgbNoise = !a->noNoise;
        if (a->width > 0 || a->height > 0 || a->focal > 0) {
            Intrinsics& k = co.intrinsics;
            if (a->width > 0) k.width = a->width;
            if (a->height > 0) k.height = a->height;
            if (a->focal > 0) k.fx = k.fy = a->focal;
            k.cx = (k.width - 1) * 0.5;
            k.cy = (k.height - 1) * 0.5;
        }
        if (a->wrinkles) {
            WrinkleFieldOptions wo;
            wo.seed = a->seed;
            co.wrinkles = std::make_shared<const WrinkleField>(generateWrinkleField(rig.neutral, rig.landmarkVertices, wo));
        }
        const Eigen::VectorXd w = parseWeights(rig, a->weights);  // bad names fail before anything is written
        ensureDirectory(a->out);
        if (a->mode == "frame") {
            const Pose pose = frontalHeadPose(rig, a->distance, a->yaw, a->pitch, a->roll);
            const CaptureFrame fr = renderCapture(rig, w, pose, co, a->seed);
            writeImage(a->out + "/rgb.png", fr.rgb);
            writeDepthPng(a->out + "/depth.png", fr.depth, 1.0);
            ExrImage exr;
            exr.add("depth", fr.clean.depth);
            writeExr(a->out + "/depth_clean.exr", exr);
            writeImage(a->out + "/mask.png", fr.clean.mask);
            nlohmann::json j;
            j["intrinsics"] = toJson(fr.intrinsics);
            j["depth"] = "depth.png: 16-bit millimetres (noisy); depth_clean.exr: metres";
            j["headPose"] = {{"rotation", std::vector<double>(fr.headPose.linear().data(), fr.headPose.linear().data() + 9)},
                             {"rotationOrder", "column-major"},
                             {"translation", {fr.headPose.translation().x(), fr.headPose.translation().y(), fr.headPose.translation().z()}}};
            j["weights"] = nlohmann::json::object();
            for (int k = 0; k < rig.numShapes(); ++k)
                if (w[k] != 0) j["weights"][rig.names[k]] = w[k];
            j["landmarks"] = nlohmann::json::array();
            for (size_t k = 0; k < fr.landmarks.size(); ++k)
                j["landmarks"].push_back({fr.landmarks[k].x(), fr.landmarks[k].y(), fr.landmarkVisible[k] ? 1 : 0});
            j["seed"] = a->seed;
            j["provenance"] = provenance("facelab capture");
            writeJson(a->out + "/frame.json", j);
            // What wrinkle-synth run needs for this photo: the camera (rig frame), the
            // wrinkle-free mesh it was rendered from, its landmark vertices; and the truth.
            writeJson(a->out + "/camera.json", toJson(captureCamera(fr)));
            writeMesh(a->out + "/mesh.obj", capturedMesh(rig, w));
            writeJson(a->out + "/landmark_vertices.json", rig.landmarkVertices);
            if (co.wrinkles) {
                ExrImage truth;
                truth.add("h", heightInImage(rig.neutral, fr.clean, captureWrinkleHeight(rig, w, co)));
                writeExr(a->out + "/true_height.exr", truth);
            }
            // Preview: colour beside a depth visualization.
            cv::Mat vis(fr.depth.size(), CV_8UC3, cv::Scalar(0, 0, 0));
            double lo = 1e9, hi = 0;
            for (int y = 0; y < fr.depth.rows; ++y)
                for (int x = 0; x < fr.depth.cols; ++x)
                    if (const float z = fr.depth.at<float>(y, x); z > 0) lo = std::min(lo, double(z)), hi = std::max(hi, double(z));
            for (int y = 0; y < fr.depth.rows; ++y)
                for (int x = 0; x < fr.depth.cols; ++x)
                    if (const float z = fr.depth.at<float>(y, x); z > 0) {
                        const auto g = cv::saturate_cast<uchar>(255.0 * (hi - z) / std::max(hi - lo, 1e-6));
                        vis.at<cv::Vec3b>(y, x) = cv::Vec3b(g, g, g);
                    }
            cv::Mat both;
            cv::hconcat(fr.rgb, vis, both);
            writeImage(a->out + "/preview.png", both);
            std::cout << "facelab capture: " << fr.clean.report() << " -> " << a->out << "\n";
        } else if (a->mode == "sequence") {
            TrajectoryOptions to;
            to.kind = a->trajectory == "sweep" ? TrajectoryKind::Sweep : TrajectoryKind::SmoothRandom;
            to.frames = a->frames;
            to.distanceM = a->distance;
            to.seed = a->seed;
            to.shapes = splitList(a->shapes);
            const Trajectory tr = makeTrajectory(rig, to);
            writeTumSequence(a->out, rig, tr, co, a->seed, terminalProgress());
            std::cout << "facelab capture: " << tr.timestamps.size() << " frames (TUM RGB-D) -> " << a->out << "\n";
        } else {
            ScanSetOptions so;
            so.distanceM = a->distance;
            const auto names = splitList(a->expressions);
            writeScanSet(a->out, rig, names, so, co, a->seed, terminalProgress());
            std::cout << "facelab capture: scan sets of " << names.size() << " expressions x " << so.yawsDeg.size()
                      << " views -> " << a->out << "\n";
        }
        exitCode = 0;
    });
}

}  // namespace wrinkle::cli
