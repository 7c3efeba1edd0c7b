// Wrinkle map files: EXR displacement (h, mask) + 16-bit tangent-space normal PNG.
#include "wrinkle/wrinklemap/wrinkle_map_io.hpp"

#include <filesystem>

#include "wrinkle/error.hpp"
#include "wrinkle/io/image_io.hpp"

namespace wrinkle {

namespace {

std::string sizeText(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

}  // namespace

nlohmann::json WrinkleMapFiles::toJson() const {
    nlohmann::json j{{"displacement", displacement}, {"channel", "h"},       {"maskChannel", "mask"},
                     {"units", "mm"},                {"width", width},       {"height", height},
                     {"mmPerTexel", mmPerTexel},     {"maxAbsMm", maxAbsMm}};
    if (!normal.empty()) j["normal"] = normal;
    return j;
}

WrinkleMapFiles WrinkleMapFiles::fromJson(const nlohmann::json& j, const std::string& dir, const std::string& what) {
    if (!j.is_object() || !j.contains("displacement") || !j["displacement"].is_string())
        throw InvalidInputError(fileMessage(what, "a wrinkle map entry needs a \"displacement\" file"));
    WrinkleMapFiles f;
    f.displacement = dir + "/" + j["displacement"].get<std::string>();
    if (j.contains("normal")) {
        if (!j["normal"].is_string()) throw InvalidInputError(fileMessage(what, "wrinkle map \"normal\" is not a string"));
        f.normal = dir + "/" + j["normal"].get<std::string>();
    }
    auto getInt = [&](const char* k) {
        if (!j.contains(k)) return 0;
        if (!j[k].is_number_integer() || j[k].get<int>() <= 0 || j[k].get<int>() > kMaxImageSide)
            throw InvalidInputError(fileMessage(what, std::string("wrinkle map \"") + k + "\" is not a size in 1.." +
                                                          std::to_string(kMaxImageSide)));
        return j[k].get<int>();
    };
    f.width = getInt("width");
    f.height = getInt("height");
    if (j.contains("mmPerTexel") && j["mmPerTexel"].is_number()) f.mmPerTexel = j["mmPerTexel"].get<double>();
    if (j.contains("maxAbsMm") && j["maxAbsMm"].is_number()) f.maxAbsMm = j["maxAbsMm"].get<double>();
    return f;
}

WrinkleMapFiles writeWrinkleMap(const std::string& dir, const std::string& stem, const WrinkleMap& map, const FaceMesh* mesh) {
    map.validate("writeWrinkleMap");
    WrinkleMapFiles f;
    f.displacement = stem + ".exr";
    f.width = map.width();
    f.height = map.height();
    f.mmPerTexel = map.mmPerTexel;
    f.maxAbsMm = map.maxAbsMm();
    ExrImage exr;
    exr.add("h", map.displacementMm);
    cv::Mat m;
    if (map.mask.empty()) m = cv::Mat::zeros(map.displacementMm.size(), CV_32F);
    else map.mask.convertTo(m, CV_32F, 1.0 / 255.0);
    exr.add("mask", m);
    writeExr(dir + "/" + f.displacement, exr);
    if (mesh) {
        f.normal = stem + "_normal.png";
        writeImage(dir + "/" + f.normal, tangentNormalMap(map.displacementMm, *mesh));
    }
    return f;
}

cv::Mat readWrinkleNormalMap(const WrinkleMapFiles& f) {
    if (f.normal.empty()) throw InvalidInputError("wrinkle map " + f.displacement + ": no normal map listed");
    const cv::Mat n = readImageUnchanged(f.normal);  // IoError: missing, truncated, not an image
    if (n.depth() != CV_16U || n.channels() != 3)
        throw InvalidInputError(fileMessage(f.normal, "a wrinkle normal map must be a 16-bit RGB PNG"));
    if (f.width > 0 && (n.cols != f.width || n.rows != f.height))
        throw InvalidInputError(fileMessage(f.normal, "normal map is " + sizeText(n.cols, n.rows) + ", the manifest says " +
                                                          sizeText(f.width, f.height)));
    return n;
}

WrinkleMap readWrinkleMap(const WrinkleMapFiles& f, const std::string& name) {
    if (f.displacement.empty()) throw InvalidInputError("wrinkle map '" + name + "': no displacement file listed");
    const ExrImage exr = readExr(f.displacement, {"h"});  // IoError: missing / truncated; InvalidInputError: no h
    WrinkleMap map;
    map.name = name;
    map.displacementMm = exr.channel("h").clone();
    if (f.width > 0 && (exr.width() != f.width || exr.height() != f.height))
        throw InvalidInputError(fileMessage(f.displacement, "wrinkle map is " + sizeText(exr.width(), exr.height()) +
                                                                ", the manifest says " + sizeText(f.width, f.height)));
    if (exr.has("mask")) {
        cv::Mat m;
        exr.channel("mask").convertTo(m, CV_8U, 255.0);
        map.mask = m;
    }
    map.mmPerTexel = f.mmPerTexel;
    if (!cv::checkRange(map.displacementMm))
        throw InvalidInputError(fileMessage(f.displacement, "channel h has NaN or Inf"));
    if (!f.normal.empty()) {
        const cv::Mat n = readWrinkleNormalMap(f);
        if (n.size() != map.displacementMm.size())
            throw InvalidInputError(fileMessage(f.normal, "normal map is " + sizeText(n.cols, n.rows) + ", the displacement " +
                                                              sizeText(map.width(), map.height())));
    }
    return map;
}

}  // namespace wrinkle
