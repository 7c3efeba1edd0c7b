// Rig construction from capture folders (paper section 4).
#include "detail/fs_query.hpp"
#include "wrinkle/blendshape/rig_builder.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "wrinkle/capture/frame_sources.hpp"
#include "wrinkle/detect/landmarks.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/io/json_io.hpp"

namespace wrinkle {

namespace fs = std::filesystem;

std::string RigBuildResult::report() const {
    std::ostringstream s;
    s << "rig: " << rig.numShapes() << " expressions + neutral, " << rig.numVertices() << " vertices ("
      << rig.neutral.units << "), " << (templateShapes > 0 ? std::to_string(templateShapes) + " of them from the template, " : std::string()) << skipped.size() << " captures skipped, " << seconds << " s";
    return s.str();
}

nlohmann::json RigBuildResult::toJson() const {
    nlohmann::json caps = nlohmann::json::array();
    for (const auto& c : captures)
        caps.push_back({{"name", c.name},
                        {"source", c.source},
                        {"used", c.used},
                        {"skippedReason", c.skippedReason},
                        {"frames", c.frames},
                        {"framesUsed", c.framesUsed},
                        {"frameProblems", c.frameProblems},
                        {"fusionSeconds", c.fusionSeconds},
                        {"fitSeconds", c.fitSeconds},
                        {"fusion", c.fusionReport},
                        {"fit", c.fitReport}});
    return {{"captures", caps},
            {"skipped", skipped},
            {"templateShapes", templateShapes},
            {"neutralFit", neutralFit.report()},
            {"identity", std::vector<double>(neutralFit.identity.data(),
                                             neutralFit.identity.data() + neutralFit.identity.size())},
            {"seconds", seconds}};
}

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

std::vector<std::string> splitCsv(const std::string& line) {
    std::vector<std::string> out;
    std::stringstream ss(line);
    std::string item;
    while (std::getline(ss, item, ',')) out.push_back(item);
    return out;
}

// facelab landmarks.csv: rows "timestamp,x0,y0,visible0,...": attach to frames by timestamp.
void attachCsvLandmarks(const std::string& path, std::vector<Frame>& frames) {
    std::ifstream f(path);
    if (!f) return;
    std::string line;
    std::getline(f, line);  // header
    while (std::getline(f, line)) {
        const auto cells = splitCsv(line);
        if (cells.size() < 4 || (cells.size() - 1) % 3 != 0) continue;
        double t = 0;
        try {
            t = std::stod(cells[0]);
        } catch (...) {
            continue;
        }
        for (auto& fr : frames) {
            if (std::abs(fr.timestamp - t) > 1e-4 || !fr.landmarks.empty()) continue;
            for (size_t k = 1; k + 2 < cells.size(); k += 3) {
                double x = std::numeric_limits<double>::quiet_NaN(), y = x;
                try {
                    if (std::stoi(cells[k + 2]) != 0) {
                        x = std::stod(cells[k]);
                        y = std::stod(cells[k + 1]);
                    }
                } catch (...) {
                }
                fr.landmarks.emplace_back(x, y);
            }
        }
    }
}

std::vector<std::string> listCaptures(const std::string& dir) {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir))
        if (e.is_directory()) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
}

}  // namespace

int addTemplateShapes(const RigTemplate& templ, RigBuildResult& res) {
    const int before = res.templateShapes;
    std::vector<std::string> given = res.rig.names;
    for (const auto& r : paperExpressionRecipes())
        if (std::find(res.rig.names.begin(), res.rig.names.end(), r.name) != res.rig.names.end() &&
            templ.rig.find(r.name) < 0)
            for (const auto& sh : r.shapes)
                if (sh.second >= 0.8) given.push_back(sh.first);  // the recipe's main shapes, not grin's 0.5 lip parts
    for (int k = 0; k < templ.rig.numShapes(); ++k) {
        const std::string& name = templ.rig.names[k];
        if (std::find(given.begin(), given.end(), name) != given.end()) continue;
        res.rig.names.push_back(name);
        res.rig.deltas.push_back(templ.rig.deltas[k]);
        res.info.sources.push_back("template:" + templ.name);
        FrontalView view;
        view.captured = false;
        view.camera.worldToCamera = res.neutralFit.pose;
        res.views.push_back(view);
        ++res.templateShapes;
    }
    return res.templateShapes - before;
}

std::vector<Frame> readCapture(const std::string& dir, int maxFrames) {
    if (!detail::isDirectory(dir)) throw IoError(fileMessage(dir, "capture folder not found"));
    std::unique_ptr<FrameSource> src = openSource(dir);
    std::vector<Frame> frames;
    Frame f;
    while ((maxFrames <= 0 || static_cast<int>(frames.size()) < maxFrames) && src->next(f)) frames.push_back(f);
    if (detail::pathExists(dir + "/landmarks.csv")) attachCsvLandmarks(dir + "/landmarks.csv", frames);
    if (detail::pathExists(dir + "/landmarks.json") && !frames.empty()) {
        const FaceLandmarks lm = landmarksFromJson(readJson(dir + "/landmarks.json"), dir + "/landmarks.json");
        frames.front().landmarks.clear();
        for (const auto& p : lm.points) frames.front().landmarks.emplace_back(p.x, p.y);
    }
    return frames;
}

RigBuildResult buildRig(const std::string& capturesDir, const RigBuildOptions& options,
                        const ProgressCallback& progress) {
    return buildRig(loadRigTemplate(options.templateSpec), capturesDir, options, progress);
}

RigBuildResult buildRig(const RigTemplate& templ, const std::string& capturesDir, const RigBuildOptions& o,
                        const ProgressCallback& progress) {
    const auto t0 = Clock::now();
    if (!detail::isDirectory(capturesDir)) throw InvalidInputError(fileMessage(capturesDir, "captures folder not found"));
    templ.rig.validate("template '" + templ.name + "'");
    const std::string neutralDir = capturesDir + "/" + o.neutralName;
    if (!detail::isDirectory(neutralDir))
        throw InvalidInputError(fileMessage(capturesDir, "no '" + o.neutralName + "' capture folder (the neutral is required)"));
    std::vector<std::string> names = o.expressions;
    if (names.empty())
        for (const auto& n : listCaptures(capturesDir))
            if (n != o.neutralName) names.push_back(n);
    const double steps = 1.0 + names.size();

    RigBuildResult res;
    // Reads and fuses one capture; fills its report. Returns false (with a reason) when unusable.
    auto fuse = [&](const std::string& name, CaptureBuildReport& rep, FusedScan& scan) {
        rep.name = name;
        rep.source = capturesDir + "/" + name;
        const auto tf = Clock::now();
        std::vector<Frame> frames;
        try {
            frames = readCapture(rep.source, o.maxFramesPerCapture);
        } catch (const Error& e) {
            rep.skippedReason = e.what();
            return false;
        }
        rep.frames = static_cast<int>(frames.size());
        if (frames.empty()) {
            rep.skippedReason = "no frames";
            return false;
        }
        const ScanFusionResult fr = fuseScans(frames, o.fusion);
        rep.fusionSeconds = since(tf);
        rep.framesUsed = fr.framesUsed;
        rep.frameProblems = fr.skipped;
        rep.fusionReport = fr.report();
        if (fr.scan.validPixels < o.fusion.minValidPixels) {
            rep.skippedReason = "no usable scan (" + std::to_string(fr.framesUsed) + " of " +
                                std::to_string(frames.size()) + " frames usable" +
                                (fr.skipped.empty() ? std::string() : "; " + fr.skipped.front()) + ")";
            return false;
        }
        scan = fr.scan;
        return true;
    };

    reportProgress(progress, "neutral", 0.0);
    CaptureBuildReport nrep;
    FusedScan nscan;
    if (!fuse(o.neutralName, nrep, nscan))
        throw InvalidInputError(fileMessage(neutralDir, "the neutral capture is unusable: " + nrep.skippedReason));
    {
        const auto tf = Clock::now();
        const ScanTarget target = makeScanTarget(nscan);
        res.neutralFit = fitNeutral(templ, target, o.neutral);
        nrep.fitSeconds = since(tf);
        nrep.fitReport = res.neutralFit.report();
        nrep.used = true;
    }
    res.captures.push_back(nrep);
    res.rig.neutral = res.neutralFit.neutral;
    res.rig.landmarkVertices = templ.rig.landmarkVertices;
    res.rig.rigidVertices = templ.rig.rigidVertices;
    res.info.neutralSource = nrep.source;
    reportProgress(progress, "neutral", 1.0 / steps);

    for (size_t e = 0; e < names.size(); ++e) {
        CaptureBuildReport rep;
        FusedScan scan;
        if (fuse(names[e], rep, scan)) {
            try {
                const auto tf = Clock::now();
                const ScanTarget target = makeScanTarget(scan);
                ExpressionFitResult fit = fitExpression(templ, res.neutralFit, names[e], target, o.expression);
                rep.fitSeconds = since(tf);
                rep.fitReport = fit.report();
                res.rig.names.push_back(names[e]);
                res.rig.deltas.push_back(fit.vertices - res.rig.neutral.vertices);
                res.info.sources.push_back(rep.source);
                FrontalView view;
                view.rgb = scan.rgb;
                view.camera.intrinsics = scan.intrinsics;
                view.camera.worldToCamera = fit.pose;
                res.views.push_back(view);
                res.expressionFits.push_back(std::move(fit));
                rep.used = true;
            } catch (const Error& err) {
                rep.skippedReason = std::string("fit failed: ") + err.what();
            }
        }
        if (!rep.used) res.skipped.push_back(names[e] + ": " + rep.skippedReason);
        res.captures.push_back(rep);
        reportProgress(progress, names[e], (2.0 + e) / steps);
    }
    if (o.addTemplateShapes) addTemplateShapes(templ, res);
    res.seconds = since(t0);
    res.info.tool = "face-track build-rig";
    res.info.build = res.toJson();
    res.info.build["template"] = templ.name;
    res.rig.validate("built rig");
    return res;
}

}  // namespace wrinkle
