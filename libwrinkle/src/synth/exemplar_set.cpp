// Exemplar sets on disk: one EXR per exemplar + manifest.json (see exemplar_set.hpp).
#include "detail/fs_query.hpp"
#include "wrinkle/synth/exemplar_set.hpp"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/imgproc.hpp>

#include "wrinkle/error.hpp"
#include "wrinkle/io/atomic_file.hpp"
#include "wrinkle/io/image_io.hpp"
#include "wrinkle/io/json_io.hpp"

namespace wrinkle {
namespace {

void checkPlane(const cv::Mat& m, const cv::Size& size, const std::string& what, const std::string& plane) {
    if (m.empty()) throw InvalidInputError(what + ": channel '" + plane + "' is empty");
    if (m.type() != CV_32FC1) throw InvalidInputError(what + ": channel '" + plane + "' must be CV_32F");
    if (m.size() != size)
        throw InvalidInputError(what + ": channel '" + plane + "' is " + std::to_string(m.cols) + "x" +
                                std::to_string(m.rows) + ", expected " + std::to_string(size.width) + "x" +
                                std::to_string(size.height));
}

std::string fileNameFor(int index, const std::string& name) {
    std::string clean;
    for (char c : name) clean += (std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-') ? c : '_';
    if (clean.empty()) clean = "exemplar";
    char prefix[16];
    std::snprintf(prefix, sizeof prefix, "%02d_", index);
    return prefix + clean + ".exr";
}

}  // namespace

bool ExemplarSet::texturesShareOneLight() const {
    bool allRelit = !exemplars.empty(), sameRotation = true;
    for (const Exemplar& e : exemplars) {
        allRelit = allRelit && e.meta.is_object() && e.meta.contains("relit");
        sameRotation = sameRotation && std::fabs(std::remainder(e.rotationDeg - exemplars.front().rotationDeg, 360.0)) < 0.5;
    }
    return allRelit || sameRotation;
}

cv::Mat Exemplar::validMask() const {
    if (mask.empty()) return cv::Mat(h.size(), CV_8U, cv::Scalar(255));
    cv::Mat m;
    cv::compare(mask, 0, m, cv::CMP_NE);
    return m;
}

void Exemplar::validate(const std::string& what) const {
    const std::string w = name.empty() ? what : what + " '" + name + "'";
    if (h.empty()) throw InvalidInputError(w + ": height image is empty");
    if (h.cols < 3 || h.rows < 3) throw InvalidInputError(w + ": exemplar smaller than 3x3");
    checkPlane(h, h.size(), w, "h");
    checkPlane(gx, h.size(), w, "gx");
    checkPlane(gy, h.size(), w, "gy");
    if (!mask.empty() && (mask.type() != CV_8UC1 || mask.size() != h.size()))
        throw InvalidInputError(w + ": mask must be CV_8U of the height image's size");
    if (!(mmPerPixel > 0.0) || !std::isfinite(mmPerPixel)) throw InvalidInputError(w + ": mmPerPixel must be > 0");
    const cv::Mat valid = validMask();
    if (cv::countNonZero(valid) == 0) throw InvalidInputError(w + ": no valid texels");
    for (int y = 0; y < h.rows; ++y) {
        const uchar* v = valid.ptr<uchar>(y);
        const float *a = gx.ptr<float>(y), *b = gy.ptr<float>(y), *c = h.ptr<float>(y);
        for (int x = 0; x < h.cols; ++x)
            if (v[x] && !(std::isfinite(a[x]) && std::isfinite(b[x]) && std::isfinite(c[x])))
                throw InvalidInputError(w + ": non-finite value at valid texel (" + std::to_string(x) + ", " +
                                        std::to_string(y) + ")");
    }
}

void ExemplarSet::validate(const std::string& what) const {
    if (exemplars.empty()) throw InvalidInputError(what + ": no exemplars");
    for (std::size_t i = 0; i < exemplars.size(); ++i)
        exemplars[i].validate(what + " exemplar " + std::to_string(i));
}

ExemplarSet ExemplarSet::load(const std::string& folder) {
    namespace fs = std::filesystem;
    const std::string manifestPath = (fs::path(folder) / "manifest.json").string();
    if (!detail::isDirectory(folder)) throw IoError(fileMessage(folder, "exemplar set folder not found"));
    const nlohmann::json j = readJson(manifestPath);
    requireKeys(j, {"exemplars"}, manifestPath);
    if (!j["exemplars"].is_array() || j["exemplars"].empty())
        throw InvalidInputError(fileMessage(manifestPath, "'exemplars' must be a non-empty array"));
    ExemplarSet set;
    set.folder = folder;
    try {  // wrong JSON types (a number where a file name belongs, ...) name the manifest
        set.lambdaHint = j.value("lambdaHint", 10.0);
        if (j.contains("gradientKind"))
            set.gradientKind = parseGradientKind(j["gradientKind"].get<std::string>(), manifestPath + ": 'gradientKind'");
        if (j.contains("meta")) set.meta = j["meta"];
        for (const auto& e : j["exemplars"]) {
            requireKeys(e, {"file", "mmPerPixel"}, manifestPath);
            const std::string file = (fs::path(folder) / e["file"].get<std::string>()).string();
            const ExrImage img = readExr(file, {"gx", "gy", "h"});
            Exemplar ex;
            ex.name = e.value("name", fs::path(file).stem().string());
            ex.gx = img.channel("gx").clone();
            ex.gy = img.channel("gy").clone();
            ex.h = img.channel("h").clone();
            if (img.has("mask")) {
                cv::Mat m;
                cv::compare(img.channel("mask"), 0.5, m, cv::CMP_GT);  // 255 where valid
                ex.mask = m;
            }
            ex.mmPerPixel = e["mmPerPixel"].get<double>();
            ex.rotationDeg = e.value("rotationDeg", 0.0);
            if (e.contains("meta")) ex.meta = e["meta"];
            ex.validate(file);
            set.exemplars.push_back(std::move(ex));
        }
    } catch (const nlohmann::json::exception& e) {
        throw InvalidInputError(fileMessage(manifestPath, std::string("bad manifest entry: ") + e.what()));
    }
    return set;
}

void ExemplarSet::save(const std::string& dir) const {
    namespace fs = std::filesystem;
    validate(dir);
    ensureDirectory(dir);
    nlohmann::json list = nlohmann::json::array();
    for (std::size_t i = 0; i < exemplars.size(); ++i) {
        const Exemplar& ex = exemplars[i];
        const std::string file = fileNameFor(static_cast<int>(i), ex.name);
        ExrImage img;
        img.add("gx", ex.gx);
        img.add("gy", ex.gy);
        img.add("h", ex.h);
        cv::Mat m;
        ex.validMask().convertTo(m, CV_32F, 1.0 / 255.0);
        img.add("mask", m);
        writeExr((fs::path(dir) / file).string(), img);
        list.push_back({{"name", ex.name},
                        {"file", file},
                        {"mmPerPixel", ex.mmPerPixel},
                        {"rotationDeg", ex.rotationDeg},
                        {"width", ex.width()},
                        {"height", ex.height()},
                        {"meta", ex.meta}});
    }
    nlohmann::json j = {{"format", "wrinkle-exemplar-set"}, {"version", 1},       {"lambdaHint", lambdaHint},
                        {"provenance", provenance("libwrinkle")}, {"meta", meta}, {"exemplars", list}};
    if (gradientKind != GradientKind::Unknown) j["gradientKind"] = toString(gradientKind);
    writeJson((fs::path(dir) / "manifest.json").string(), j);
}

}  // namespace wrinkle
