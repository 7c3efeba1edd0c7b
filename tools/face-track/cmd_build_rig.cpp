// face-track build-rig: a personalized blendshape rig from RGB-D captures of
// held expressions (paper section 4), written as an OBJ folder + manifest.json
// and rig.gltf (morph targets); with --exemplars also the wrinkled version of
// every expression (wrinkled/<name>.obj, wrinkled/<name>.refined.obj, the wrinkle
// map wrinkled/<name>.exr + <name>_normal.png and rig_wrinkled.gltf, blendshape/rig_wrinkles.hpp).
//   face-track build-rig --captures DIR --out RIG [--template builtin|ict|DIR] [--exemplars DIR]
//                        [--no-template-shapes] [--expression-prior X] [--no-expression-refine]
#include <iostream>
#include <memory>
#include <sstream>

#include "cli_common.hpp"
#include "commands.hpp"
#include "wrinkle/blendshape/rig_builder.hpp"
#include "wrinkle/blendshape/rig_io.hpp"
#include "wrinkle/blendshape/rig_wrinkles.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/io/json_io.hpp"

namespace wrinkle::cli {

void addBuildRigCommand(CLI::App& app, int& exitCode) {
    auto* cmd = app.add_subcommand("build-rig", "build a personalized blendshape rig from capture folders (one per expression)");
    struct Args {
        std::string captures, out, templ = "builtin", exemplars, init = "template", expressions;
        bool nonrigid = false, gltf = true, refined = true, templateShapes = true, expressionRefine = true;
        double expressionPrior = ExpressionFitOptions{}.weights.regularization;
        int maxFrames = 0, threads = 2;
    };
    auto a = std::make_shared<Args>();
    cmd->add_option("--captures", a->captures, "folder of captures: <name>/ per expression (TUM RGB-D), 'neutral' required")
        ->required();
    cmd->add_option("--out", a->out, "output rig folder (manifest.json, neutral.obj, <name>.obj, rig.gltf)")->required();
    cmd->add_option("--template", a->templ, "template: builtin, ict, an ICT-FaceKit folder or a rig folder")
        ->capture_default_str();
    cmd->add_option("--exemplars", a->exemplars,
                    "exemplar set folder (wrinkle-extract): also synthesize the wrinkled version of every expression "
                    "from its frontal frame (wrinkled/<name>.obj, its wrinkle map wrinkled/<name>.exr + _normal.png in "
                    "the rig's UV space, rig_wrinkled.gltf with the maps as textures)");
    cmd->add_option("--synth-threads", a->threads, "wrinkle synthesis threads")->capture_default_str();
    cmd->add_flag("!--no-refined", a->refined, "with --exemplars: do not write the refined wrinkled meshes");
    cmd->add_option("--init", a->init, "expression start: template (template delta + weights) or neutral (pure warp)")
        ->check(CLI::IsMember({"template", "neutral"}))
        ->capture_default_str();
    cmd->add_flag("--nonrigid", a->nonrigid, "also run cluster-rigid non-rigid registration (always on with --init neutral)");
    cmd->add_flag("--template-shapes,!--no-template-shapes", a->templateShapes,
                  "add every template shape no capture gives, as the template's delta on the fitted neutral (the "
                  "default: a real performance moves most shapes; ICT template, 20 captures: 57 shapes, track_bench "
                  "--real-pipeline 20 seed 7 tracking error 1.39 mm, 1.10 mm with --expression-prior 3 "
                  "--no-expression-refine on people who move like the template; README \"face-track build-rig\"); "
                  "--no-template-shapes: the captured expressions only (the paper's rig)");
    cmd->add_option("--expression-prior", a->expressionPrior,
                    "Tikhonov weight keeping an expression's template-delta weights at their start (mm^2; larger = "
                    "closer to the template)")
        ->capture_default_str();
    cmd->add_flag("!--no-expression-refine", a->expressionRefine,
                  "no normal refinement of the expressions onto their scans (the fitted template mix is kept; the "
                  "refinement moves only vertices facing the capture camera within 60 deg)");
    cmd->add_option("--expressions", a->expressions, "comma-separated capture names to use (default: all)");
    cmd->add_option("--max-frames", a->maxFrames, "frames read per capture (0 = all)")->capture_default_str();
    cmd->add_flag("!--no-gltf", a->gltf, "do not write rig.gltf");
    cmd->callback([a, &exitCode] {
        RigBuildOptions o;
        o.templateSpec = a->templ;
        o.maxFramesPerCapture = a->maxFrames;
        o.expression.init = a->init == "neutral" ? ExpressionInit::Neutral : ExpressionInit::TemplateDelta;
        o.expression.fitTemplateWeights = a->init != "neutral";
        o.expression.nonrigid = a->nonrigid || a->init == "neutral";
        o.expression.weights.regularization = a->expressionPrior;
        o.expression.refine = a->expressionRefine;
        o.addTemplateShapes = a->templateShapes;
        if (!a->expressions.empty()) {
            std::stringstream ss(a->expressions);
            std::string n;
            while (std::getline(ss, n, ','))
                if (!n.empty()) o.expressions.push_back(n);
        }
        ExemplarSet exemplars;
        if (!a->exemplars.empty()) exemplars = ExemplarSet::load(a->exemplars);  // fail before the build, not after
        const RigTemplate templ = loadRigTemplate(a->templ);
        auto bar = terminalProgress();
        const RigBuildResult r = buildRig(templ, a->captures, o, [&](const std::string& stage, double f) {
            if (bar) bar("build-rig " + stage, f);
        });
        for (const auto& c : r.captures) {
            std::cout << "  " << c.name << ": ";
            if (c.used)
                std::cout << c.framesUsed << "/" << c.frames << " scans, fusion " << c.fusionSeconds << " s, fit "
                          << c.fitSeconds << " s; " << c.fitReport << "\n";
            else
                std::cout << "SKIPPED: " << c.skippedReason << "\n";
            for (size_t k = 0; k < c.frameProblems.size() && k < 3; ++k) std::cout << "      " << c.frameProblems[k] << "\n";
            if (c.frameProblems.size() > 3) std::cout << "      (" << c.frameProblems.size() - 3 << " more)\n";
        }
        RigFolderInfo info = r.info;
        RigWrinkleResult wr;
        if (!exemplars.empty()) {
            RigWrinkleOptions wo;
            wo.synth.synth.threads = a->threads;
            wo.keepRefined = a->refined;
            wr = synthesizeRigWrinkles(r, exemplars, wo, [&](const std::string& stage, double f) {
                if (bar) bar("build-rig " + stage, f);
            });
            for (const auto& e : wr.expressions) std::cout << "  " << e.line() << "\n";
            wr.addTo(info);
            info.build["wrinkles"]["exemplars"] = a->exemplars;
        }
        writeRigFolder(a->out, r.rig, info);
        // glTF morph targets need one topology, and the wrinkle stage's refinement gives
        // every expression its own, so the wrinkled glTF is a second rig: the same neutral
        // with the wrinkled shapes at the rig's vertices as its targets (what the rig's
        // vertex spacing can carry of the wrinkles); the refined meshes, with the full
        // wrinkle detail, are OBJ files beside them (rig_wrinkles.hpp).
        std::string gltf;
        if (a->gltf) {
            gltf = "; " + exportGltf(a->out + "/rig.gltf", r.rig).report();
            if (!wr.shapes.empty()) {
                std::vector<WrinkleMap> maps;  // the wrinkle maps as textures (rig_io.hpp GltfExportOptions)
                for (const auto& s : wr.shapes)
                    if (!s.map.empty()) maps.push_back(s.map);
                GltfExportOptions go;
                if (!maps.empty()) go.wrinkleMaps = &maps;
                gltf += "; wrinkled " + exportGltf(a->out + "/rig_wrinkled.gltf", wrinkledRig(r.rig, wr.shapes), go).report();
            }
        }
        std::cout << "face-track build-rig: " << r.report() << gltf << " -> " << a->out << "\n";
        if (!exemplars.empty()) std::cout << "face-track build-rig: " << wr.report() << "\n";
        exitCode = kExitOk;  // skipped captures are reported above, the rig is complete without them
    });
}

}  // namespace wrinkle::cli
