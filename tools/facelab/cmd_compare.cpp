// facelab compare: scores pipeline outputs against the face lab's ground truth
// (synthesized height vs true height, tracked vs true weights and pose, built vs
// true rig); the figures come from facelab/evaluation.hpp.
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "wrinkle/blendshape/rig_io.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/facelab/evaluation.hpp"
#include "wrinkle/io/image_io.hpp"
#include "wrinkle/io/json_io.hpp"
#include "wrinkle/io/mesh_io.hpp"
#include "wrinkle/render/renderer.hpp"

namespace wrinkle::cli {

void addCompareCommand(CLI::App& app, int& exitCode) {
    auto* cmd = app.add_subcommand(
        "compare", "score outputs against ground truth: --height vs --true-height, --tracking vs --true-sequence, "
                   "--rig vs --true-rig (any of the three)");
    struct Args {
        std::string height, trueHeight, tracking, trueSequence, rig, trueRig = "builtin", report, picture, photo, mesh, meshUnits = "mm",
            camera;
        double furrowMm = 0.05;
        int pictureHeight = 320;
        bool noAlign = false, allFrames = false;
    };
    auto a = std::make_shared<Args>();
    cmd->add_option("--height", a->height, "synthesized height EXR (channel h; its 'mask' channel, when present, is compared)");
    cmd->add_option("--true-height", a->trueHeight, "true height EXR of the same pixels (facelab capture's true_height.exr)");
    cmd->add_option("--picture", a->picture, "heights: also write a PNG: photo | true | synthesized height (| --mesh)");
    cmd->add_option("--photo", a->photo, "--picture: the photo the height was synthesized from");
    cmd->add_option("--mesh", a->mesh, "--picture: a mesh to render with --camera, e.g. the run's wrinkled.obj");
    cmd->add_option("--mesh-units", a->meshUnits, "--picture: units of --mesh (mm, cm, m; ICT meshes are cm)")
        ->capture_default_str();
    cmd->add_option("--camera", a->camera, "--picture: camera JSON of the photo");
    cmd->add_option("--picture-height", a->pictureHeight, "--picture: height of each tile, px (the face's box is scaled to it)")
        ->check(CLI::Range(16, 4096))
        ->capture_default_str();
    cmd->add_option("--furrow-mm", a->furrowMm, "true heights below -this count as furrows (coverage)")->capture_default_str();
    cmd->add_option("--tracking", a->tracking, "face-track run's tracking.csv");
    cmd->add_option("--true-sequence", a->trueSequence, "the facelab TUM sequence it tracked (weights.csv, groundtruth.txt)");
    cmd->add_flag("--all-frames", a->allFrames, "also score held / lost frames");
    cmd->add_option("--rig", a->rig, "built rig folder (face-track build-rig)");
    cmd->add_option("--true-rig", a->trueRig, "the true rig: builtin, ict or an ICT-FaceKit folder")->capture_default_str();
    cmd->add_flag("--no-align", a->noAlign, "rig: no rigid alignment of the neutrals before scoring");
    cmd->add_option("--report", a->report, "also write the figures as JSON");
    cmd->callback([a, &exitCode] {
        const bool heights = !a->height.empty() || !a->trueHeight.empty();
        const bool track = !a->tracking.empty() || !a->trueSequence.empty();
        if (heights && (a->height.empty() || a->trueHeight.empty()))
            throw InvalidInputError("compare: give both --height and --true-height");
        if (track && (a->tracking.empty() || a->trueSequence.empty()))
            throw InvalidInputError("compare: give both --tracking and --true-sequence");
        if (!heights && !track && a->rig.empty())
            throw InvalidInputError("compare: nothing to compare (--height, --tracking or --rig)");
        nlohmann::json j;
        if (heights) {
            const ExrImage s = readExr(a->height, {"h"});
            const ExrImage t = readExr(a->trueHeight, {"h"});
            const HeightComparison c =
                compareHeights(s.channel("h"), t.channel("h"), s.has("mask") ? s.channel("mask") : cv::Mat(), a->furrowMm);
            std::cout << c.report() << "\n";
            j["height"] = c.toJson();
            if (!a->picture.empty()) {
                if (a->photo.empty()) throw InvalidInputError("compare: --picture needs --photo");
                cv::Mat rendered;
                if (!a->mesh.empty()) {
                    if (a->camera.empty()) throw InvalidInputError("compare: --mesh needs --camera");
                    RenderOptions ro;
                    ro.specular = 0.02;
                    rendered = render(readMesh(a->mesh, a->meshUnits), cameraFromJson(readJson(a->camera), a->camera), ro).rgb;
                }
                writeImage(a->picture, heightComparisonPicture(readColorImage(a->photo), t.channel("h"), s.channel("h"),
                                                               rendered, cv::Rect(), a->pictureHeight));
                std::cout << "wrote " << a->picture << "\n";
            }
        }
        if (track) {
            const TrackComparison c = compareTracks(readTrackingCsv(a->tracking), readSequenceTruth(a->trueSequence), 1e-3,
                                                    !a->allFrames);
            std::cout << c.report() << "\n";
            j["tracking"] = c.toJson();
        }
        if (!a->rig.empty()) {
            const RigComparison c = compareRigs(readRigFolder(a->rig), loadRigSpec(a->trueRig), !a->noAlign);
            std::cout << c.report() << "\n";
            j["rig"] = c.toJson();
        }
        if (!a->report.empty()) {
            j["provenance"] = provenance("facelab compare");
            writeJson(a->report, j);
        }
        exitCode = 0;
    });
}

}  // namespace wrinkle::cli
