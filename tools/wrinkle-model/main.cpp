// wrinkle-model: the compact face model (.wfm) under data/: pack it from the ICT-FaceKit
// folder (scripts/make-default-data.sh), print what a file holds, write a person's mesh.
#include <iostream>

#include "cli_common.hpp"
#include "wrinkle/config.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/facelab/landmark_calibration.hpp"
#include "wrinkle/io/mesh_io.hpp"
#include "wrinkle/model/default_data.hpp"
#include "wrinkle/model/face_model_io.hpp"
#include "wrinkle/model/ict_rig.hpp"

namespace {

void printInfo(const wrinkle::FaceModel& m) {
    std::cout << m.name << ": " << m.numVertices() << " vertices, " << m.rig.neutral.numTriangles() << " triangles, "
              << (m.rig.neutral.hasUvs() ? std::to_string(m.rig.neutral.uvs.rows()) + " UVs, " : "no UVs, ")
              << m.rig.numShapes() << " expressions, " << m.numIdentityModes() << " identity modes, "
              << m.rig.landmarkVertices.size() << " landmark vertices, " << m.rig.rigidVertices.size()
              << " rigid vertices, " << m.detectorLandmarkVertices.size() << " detector landmark vertices, units "
              << m.rig.neutral.units << "\n";
}

}  // namespace

int main(int argc, char** argv) {
    return wrinkle::cli::runTool("wrinkle-model", [&] {
        CLI::App app{"wrinkle-model: the compact face model (.wfm) that libwrinkle ships under data/"};
        app.set_version_flag("--version", WRINKLE_VERSION_STRING);
        app.require_subcommand(1);
        int exitCode = 0;

        std::string ictDir, out;
        std::vector<std::string> exclude = {"PupilDilate_L", "PupilDilate_R"};
        auto* pack = app.add_subcommand("pack", "ICT-FaceKit folder (neutral, expressions, identity modes, "
                                                "vertex_indices.json) -> one checked binary .wfm (16-bit deltas)");
        pack->add_option("--ict", ictDir, "ICT-FaceKit folder (e.g. ../shared/data/ict-facekit)")->required();
        pack->add_option("--out,-o", out, "output .wfm file")->required();
        pack->add_option("--exclude", exclude, "expressions to leave out")->capture_default_str();
        pack->callback([&] {
            wrinkle::IctRigOptions o;
            o.exclude = exclude;
            wrinkle::FaceModel m = wrinkle::loadIctFaceModel(ictDir, o);
            wrinkle::writeFaceModel(out, m);
            const wrinkle::FaceModel back = wrinkle::readFaceModel(out);
            double err = 0;
            for (int i = 0; i < m.rig.numShapes(); ++i)
                err = std::max(err, (m.rig.deltas[i] - back.rig.deltas[i]).cwiseAbs().maxCoeff());
            for (int k = 0; k < m.numIdentityModes(); ++k)
                err = std::max(err, (m.identityModes[k] - back.identityModes[k]).cwiseAbs().maxCoeff());
            printInfo(back);
            std::cout << "largest delta error after 16-bit quantization: "
                      << err * wrinkle::millimetresPerUnit(back.rig.neutral.units) << " mm\n";
            exitCode = 0;
        });

        std::string infoPath;
        auto* info = app.add_subcommand("info", "print what a .wfm holds (checks its size and checksum)");
        info->add_option("file", infoPath, ".wfm file (default: the default model found on the data search path)");
        info->callback([&] {
            if (infoPath.empty()) infoPath = wrinkle::findDefaultData(wrinkle::kDefaultFaceModelFile);
            printInfo(wrinkle::readFaceModel(infoPath));
            exitCode = 0;
        });

        std::string calPath;
        wrinkle::LandmarkCalibrationOptions co;
        auto* cal = app.add_subcommand("calibrate-landmarks",
                                       "store where dlib puts the 68 landmarks on the model (face-lab renders of random "
                                       "identities; facelab/landmark_calibration.hpp); the face fit uses them");
        cal->add_option("file", calPath, ".wfm file to update in place")->required();
        cal->add_option("--renders", co.renders, "random identities rendered")->capture_default_str();
        cal->add_option("--seed", co.seed)->capture_default_str();
        cal->callback([&] {
            wrinkle::FaceModel m = wrinkle::readFaceModel(calPath);
            wrinkle::DlibLandmarkDetector dlib;
            const wrinkle::LandmarkCalibration c = wrinkle::calibrateDetectorLandmarks(m, dlib, co);
            m.detectorLandmarkVertices = c.vertices;
            wrinkle::writeFaceModel(calPath, m);
            std::cout << c.report() << "\n";
            exitCode = 0;
        });

        std::string exportPath, meshOut;
        std::vector<double> identity;
        auto* ex = app.add_subcommand("export", "write the neutral of a person of the model as OBJ (with UVs)");
        ex->add_option("file", exportPath, ".wfm file (default: the default model)");
        ex->add_option("--identity", identity, "identity coefficients (comma-separated; default: the mean face)")
            ->delimiter(',');
        ex->add_option("--out,-o", meshOut, "output OBJ")->required();
        ex->callback([&] {
            if (exportPath.empty()) exportPath = wrinkle::findDefaultData(wrinkle::kDefaultFaceModelFile);
            const wrinkle::FaceModel m = wrinkle::readFaceModel(exportPath);
            const Eigen::VectorXd c = Eigen::Map<const Eigen::VectorXd>(identity.data(), Eigen::Index(identity.size()));
            wrinkle::writeMesh(meshOut, m.person(c).neutral);
            std::cout << "wrote " << meshOut << " (" << m.rig.neutral.units << ")\n";
            exitCode = 0;
        });

        wrinkle::cli::parse(app, argc, argv);
        return exitCode;
    });
}
