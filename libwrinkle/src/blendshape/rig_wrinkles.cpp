// Wrinkled blendshapes: the offline wrinkle stage on every expression of a rig (paper section 4).
#include "wrinkle/blendshape/rig_wrinkles.hpp"

#include <algorithm>
#include <chrono>
#include <opencv2/core.hpp>
#include <sstream>

#include "wrinkle/error.hpp"

namespace wrinkle {

namespace {
using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }
}  // namespace

std::string RigWrinkleReport::line() const {
    std::ostringstream s;
    s.precision(3);
    s << name << ": ";
    if (!ok) {
        s << "wrinkles FAILED (smooth shape kept): " << failure;
        return s.str();
    }
    s << regions << " wrinkle region(s), " << displacedRigVertices << " rig vertices displaced (max "
      << maxRigDisplacementMm << " mm), refined mesh " << refinedVertices << " vertices (" << displacedVertices
      << " displaced, max " << maxDisplacementMm << " mm)";
    if (mapSide > 0) s << ", map " << mapSide << "^2 at " << mapMmPerTexel << " mm/texel (max " << mapMaxAbsMm << " mm)";
    s << ", " << seconds << " s";
    return s.str();
}

nlohmann::json RigWrinkleReport::toJson() const {
    return {{"name", name},
            {"ok", ok},
            {"failure", failure},
            {"regions", regions},
            {"displacedVertices", displacedVertices},
            {"displacedRigVertices", displacedRigVertices},
            {"refinedVertices", refinedVertices},
            {"maxDisplacementMm", maxDisplacementMm},
            {"maxRigDisplacementMm", maxRigDisplacementMm},
            {"maxOutsideMm", maxOutsideMm},
            {"mapSide", mapSide},
            {"mapMmPerTexel", mapMmPerTexel},
            {"mapMaxAbsMm", mapMaxAbsMm},
            {"seconds", seconds}};
}

int RigWrinkleResult::failed() const {
    return static_cast<int>(std::count_if(expressions.begin(), expressions.end(), [](const auto& e) { return !e.ok; }));
}

std::string RigWrinkleResult::report() const {
    std::ostringstream s;
    s.precision(3);
    s << "wrinkles: " << shapes.size() << " of " << expressions.size() << " expressions wrinkled, " << failed()
      << " failed, " << seconds << " s";
    if (!expressions.empty()) s << " (" << seconds / double(expressions.size()) << " s per expression)";
    if (!notCaptured.empty()) s << "; " << notCaptured.size() << " template shapes without a capture kept smooth";
    return s.str();
}

void RigWrinkleResult::addTo(RigFolderInfo& info) const {
    info.wrinkled.insert(info.wrinkled.end(), shapes.begin(), shapes.end());
    for (const auto& e : expressions)
        if (!e.ok) info.wrinkledMissing.emplace_back(e.name, e.failure);
    nlohmann::json list = nlohmann::json::array();
    for (const auto& e : expressions) list.push_back(e.toJson());
    if (!info.build.is_object()) info.build = nlohmann::json::object();
    info.build["wrinkles"] = {{"expressions", list}, {"seconds", seconds}};
}

RigWrinkleResult synthesizeRigWrinkles(const Rig& rig, const std::vector<FrontalView>& views,
                                       const ExemplarSet& exemplars, const RigWrinkleOptions& o,
                                       const ProgressCallback& progress) {
    const auto t0 = Clock::now();
    rig.validate("synthesizeRigWrinkles");
    if (static_cast<int>(views.size()) != rig.numShapes())
        throw InvalidInputError("synthesizeRigWrinkles: " + std::to_string(views.size()) + " frontal views for " +
                                std::to_string(rig.numShapes()) + " rig expressions");
    exemplars.validate("synthesizeRigWrinkles: exemplar set");
    for (const auto& n : o.expressions)
        if (rig.find(n) < 0) throw InvalidInputError("synthesizeRigWrinkles: '" + n + "' is not an expression of the rig");
    std::vector<int> todo;
    RigWrinkleResult res;
    for (int i = 0; i < rig.numShapes(); ++i) {
        if (o.expressions.empty() && !views[i].captured) res.notCaptured.push_back(rig.names[i]);  // no frame to wrinkle
        else if (o.expressions.empty() || std::find(o.expressions.begin(), o.expressions.end(), rig.names[i]) != o.expressions.end())
            todo.push_back(i);
    }

    const int nv = rig.numVertices();
    const int mapSide = o.maps && rig.neutral.hasUvs() ? wrinkleMapSide(rig.neutral, o.mapOptions) : 0;
    for (size_t t = 0; t < todo.size(); ++t) {
        const int i = todo[t];
        const auto te = Clock::now();
        RigWrinkleReport rep;
        rep.name = rig.names[i];
        const std::string stage = "wrinkles " + rep.name;
        const double lo = double(t) / double(todo.size()), span = 1.0 / double(todo.size());
        reportProgress(progress, stage, lo);
        WrinkleSynthInput in;
        in.name = rep.name + " (frontal frame)";
        in.image = views[i].rgb;
        in.mesh = rig.expression(i);
        in.mesh.normals.resize(0, 3);  // recomputed by the stage from the expression's own positions
        in.mapping = ImageMapping::throughCamera(views[i].camera);
        in.exemplars = exemplars;
        in.landmarkVertices = rig.landmarkVertices;  // projected through the fitted camera
        try {
            if (!views[i].captured) throw InvalidInputError("a template shape, no capture saw it");
            if (in.image.empty()) throw InvalidInputError("the capture has no colour frame");
            const WrinkleSynthResult r = runWrinkleSynth(in, o.synth, progress ? ProgressCallback([&](const std::string& s, double f) {
                reportProgress(progress, stage + " " + s, lo + span * f);
            }) : ProgressCallback{});
            const DisplaceResult& d = r.displace;
            WrinkledShape ws;
            ws.name = rep.name;
            // The refinement keeps the input vertices first and in order (displace module),
            // so the rig-topology shape is the refined wrinkled surface at the rig's vertices.
            ws.vertices = d.mesh.vertices.topRows(nv);
            if (mapSide > 0) {
                std::vector<cv::Rect> boxes;
                for (const auto& g : r.detect.regions) boxes.push_back(g.box);
                ws.map = bakeWrinkleMap(d, boxes, mapSide, o.mapOptions);
                ws.map.name = rep.name;
                rep.mapSide = mapSide;
                rep.mapMmPerTexel = ws.map.mmPerTexel;
                rep.mapMaxAbsMm = ws.map.maxAbsMm();
            }
            if (o.keepRefined) ws.refined = d.mesh;
            rep.ok = true;
            rep.regions = static_cast<int>(r.detect.regions.size());
            rep.displacedVertices = d.displacedVertices;
            rep.refinedVertices = d.mesh.numVertices();
            rep.maxDisplacementMm = d.maxDisplacementMm;
            rep.maxOutsideMm = d.maxOutsideMm;
            std::vector<bool> hood(d.inNeighbourhood.begin(), d.inNeighbourhood.begin() + nv);
            rep.displacedRigVertices = static_cast<int>(std::count(hood.begin(), hood.end(), true));
            const double mm = d.mmPerUnit;
            rep.maxRigDisplacementMm = (ws.vertices - in.mesh.vertices).rowwise().norm().maxCoeff() * mm;
            rep.synthReport = r.report();
            rep.seconds = since(te);
            ws.record = rep.toJson();
            ws.record["synth"] = rep.synthReport;
            res.shapes.push_back(std::move(ws));
            res.rigNeighbourhood.push_back(std::move(hood));
        } catch (const CancelledError&) {
            throw;  // Ctrl-C: stop the whole build, nothing half-written
        } catch (const Error& e) {
            rep.failure = e.what();
        } catch (const cv::Exception& e) {
            rep.failure = std::string("OpenCV: ") + e.what();
        }
        rep.seconds = since(te);
        res.expressions.push_back(rep);
        reportProgress(progress, stage, lo + span);
    }
    res.seconds = since(t0);
    return res;
}

RigWrinkleResult synthesizeRigWrinkles(const RigBuildResult& built, const ExemplarSet& exemplars,
                                       const RigWrinkleOptions& options, const ProgressCallback& progress) {
    return synthesizeRigWrinkles(built.rig, built.views, exemplars, options, progress);
}

}  // namespace wrinkle
