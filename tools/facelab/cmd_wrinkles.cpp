// facelab wrinkles: a ground-truth wrinkle height field in a rig's UV space.
#include <iostream>

#include "commands.hpp"
#include "wrinkle/facelab/wrinkle_field.hpp"
#include "wrinkle/io/atomic_file.hpp"
#include "wrinkle/io/image_io.hpp"
#include "wrinkle/io/json_io.hpp"
#include "wrinkle/render/preview.hpp"

namespace wrinkle::cli {

void addWrinklesCommand(CLI::App& app, int& exitCode) {
    auto* cmd = app.add_subcommand("wrinkles", "wrinkle height field (UV space, mm) with furrow records, mask, preview");
    auto rigSpec = std::make_shared<std::string>("builtin");
    auto out = std::make_shared<std::string>();
    auto o = std::make_shared<WrinkleFieldOptions>();
    cmd->add_option("--rig", *rigSpec, "builtin, ict, or an ICT-FaceKit folder")->capture_default_str();
    cmd->add_option("-o,--out", *out, "output folder")->required();
    cmd->add_option("--size", o->size, "height image side, pixels")->capture_default_str();
    cmd->add_option("--seed", o->seed, "random seed")->capture_default_str();
    cmd->add_option("--min-depth", o->minDepthMm, "mm")->capture_default_str();
    cmd->add_option("--max-depth", o->maxDepthMm, "mm")->capture_default_str();
    cmd->add_option("--forehead-lines", o->foreheadLines)->capture_default_str();
    cmd->add_option("--pores", o->poreAmplitudeMm, "pore noise std, mm")->capture_default_str();
    cmd->callback([=, &exitCode] {
        const Rig rig = loadRigSpec(*rigSpec);
        const WrinkleField wf = generateWrinkleField(rig.neutral, rig.landmarkVertices, *o);
        ensureDirectory(*out);
        ExrImage exr;
        exr.add("h", wf.heightMm);
        writeExr(*out + "/height.exr", exr);
        writeImage(*out + "/mask.png", wf.mask);
        nlohmann::json j = toJson(wf);
        j["seed"] = o->seed;
        j["height"] = "height.exr (channel h, mm, UV space, row 0 = v 1)";
        j["provenance"] = provenance("facelab wrinkles");
        writeJson(*out + "/wrinkles.json", j);
        PreviewOptions po;
        po.heightMap = wf.heightMm;
        po.threeQuarterYawDeg = 30;
        po.title = "wrinkle field (" + std::to_string(wf.wrinkles.size()) + " furrows)";
        writePreview(*out + "/preview.png", rig.neutral, po);
        po.colourByHeight = true;
        po.valueRange = o->maxDepthMm;
        writePreview(*out + "/preview_height.png", rig.neutral, po);
        std::cout << wf.report() << " -> " << *out << "\n";
        exitCode = 0;
    });
}

}  // namespace wrinkle::cli
