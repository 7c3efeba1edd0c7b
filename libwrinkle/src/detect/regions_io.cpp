// Detection outputs: regions JSON, user boxes, debug overlay.
#include "wrinkle/detect/regions_io.hpp"

#include <cmath>
#include <map>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "wrinkle/error.hpp"
#include "wrinkle/io/json_io.hpp"

namespace wrinkle {

nlohmann::json toJson(const DetectResult& r) {
    nlohmann::json j;
    j["image"] = {{"width", r.imageSize.width}, {"height", r.imageSize.height}};
    nlohmann::json regions = nlohmann::json::array();
    for (const auto& g : r.regions)
        regions.push_back({{"x", g.box.x}, {"y", g.box.y}, {"width", g.box.width}, {"height", g.box.height}, {"source", g.source},
                           {"lines", g.lines}, {"pixels", g.pixels}, {"mean_strength", g.meanStrength},
                           {"orientation_deg", g.orientationDeg}, {"longest_line", g.longestLine}});
    j["regions"] = regions;
    j["epsilon"] = r.edges.epsilon;
    j["gradient_spread"] = r.edges.spread;
    j["edge_points"] = r.edges.count;
    j["lines_kept"] = r.keptLines.size();
    std::map<std::string, int> by;
    for (const auto& l : r.removedLines) by[l.removedBy]++;
    j["lines_removed"] = by;
    j["min_line_length"] = r.minLineLengthUsed;
    j["cluster_distance"] = r.clusterDistanceUsed;
    j["region_margin"] = r.regionMarginUsed;
    j["local_epsilon_window"] = r.localWindowUsed;
    j["chain_gap"] = r.chainGapUsed;
    j["min_line_contrast"] = r.minLineContrastUsed;
    j["cluster_max_angle_deg"] = r.clusterMaxAngleUsed;
    j["wrinkle_mask_pixels"] = r.wrinkleMask.empty() ? 0 : cv::countNonZero(r.wrinkleMask);
    j["reason"] = r.reason;
    j["seconds"] = r.seconds;
    j["landmarks"] = toJson(r.landmarks);
    return j;
}

void writeRegionsJson(const std::string& path, const DetectResult& result, const std::string& tool) {
    nlohmann::json j = toJson(result);
    j["provenance"] = provenance(tool);
    writeJson(path, j);
}

namespace {

cv::Rect boxFromJson(const nlohmann::json& b, const std::string& what) {
    auto num = [&](const nlohmann::json& v) {
        if (!v.is_number()) throw InvalidInputError(what + ": box values must be numbers");
        const double d = v.get<double>();
        if (!std::isfinite(d) || std::fabs(d) > 1e7) throw InvalidInputError(what + ": box value out of range");
        return static_cast<int>(std::lround(d));
    };
    cv::Rect r;
    if (b.is_array()) {
        if (b.size() != 4) throw InvalidInputError(what + ": a box is [x, y, w, h]");
        r = cv::Rect(num(b[0]), num(b[1]), num(b[2]), num(b[3]));
    } else if (b.is_object()) {
        for (const char* k : {"x", "y"})
            if (!b.contains(k)) throw InvalidInputError(what + ": box without '" + k + "'");
        const nlohmann::json& w = b.contains("width") ? b["width"] : (b.contains("w") ? b["w"] : nlohmann::json());
        const nlohmann::json& h = b.contains("height") ? b["height"] : (b.contains("h") ? b["h"] : nlohmann::json());
        if (w.is_null() || h.is_null()) throw InvalidInputError(what + ": box without 'width'/'height'");
        r = cv::Rect(num(b["x"]), num(b["y"]), num(w), num(h));
    } else {
        throw InvalidInputError(what + ": a box is [x, y, w, h] or {x, y, width, height}");
    }
    if (r.width <= 0 || r.height <= 0) throw InvalidInputError(what + ": box width and height must be positive");
    return r;
}

}  // namespace

std::vector<cv::Rect> readUserBoxes(const std::string& path) {
    const nlohmann::json j = readJson(path);
    const nlohmann::json* list = &j;
    if (j.is_object()) {
        if (j.contains("regions")) list = &j["regions"];
        else if (j.contains("boxes")) list = &j["boxes"];
        else throw InvalidInputError(fileMessage(path, "expected key 'regions' or 'boxes'"));
    }
    if (!list->is_array()) throw InvalidInputError(fileMessage(path, "boxes must be a JSON array"));
    std::vector<cv::Rect> out;
    for (const auto& b : *list) out.push_back(boxFromJson(b, path));
    return out;
}

cv::Rect parseBox(const std::string& text, const std::string& what) {
    std::vector<double> v;
    std::stringstream ss(text);
    std::string item;
    while (std::getline(ss, item, ',')) {
        try {
            size_t used = 0;
            v.push_back(std::stod(item, &used));
            if (used != item.size()) throw std::invalid_argument(item);
        } catch (const std::exception&) {
            throw InvalidInputError(what + ": '" + text + "' is not x,y,w,h");
        }
    }
    if (v.size() != 4) throw InvalidInputError(what + ": '" + text + "' is not x,y,w,h");
    nlohmann::json a = v;
    return boxFromJson(a, what);
}

cv::Mat drawDetectOverlay(const cv::Mat& image, const DetectResult& r) {
    if (image.empty()) throw InvalidInputError("drawDetectOverlay: empty image");
    cv::Mat lum = luminance(image), grey8, out;
    lum.convertTo(grey8, CV_8U, 255.0 * 0.6, 40.0);  // dimmed so that colours stand out
    cv::cvtColor(grey8, out, cv::COLOR_GRAY2BGR);
    const int W = out.cols, H = out.rows;
    auto put = [&](const cv::Point& p, const cv::Vec3b& c) {
        if (p.x >= 0 && p.y >= 0 && p.x < W && p.y < H) out.at<cv::Vec3b>(p) = c;
    };
    const double scale = std::max(1.0, std::max(W, H) / 800.0);
    const int thick = std::max(1, static_cast<int>(std::lround(scale)));
    if (!r.edges.edges.empty() && r.edges.edges.size() == out.size())
        for (int y = 0; y < H; ++y)
            for (int x = 0; x < W; ++x)
                if (r.edges.edges.at<uchar>(y, x)) out.at<cv::Vec3b>(y, x) = cv::Vec3b(140, 60, 20);  // dark blue
    for (const auto& l : r.removedLines) {
        cv::Vec3b c(0, 0, 230);                                          // red: facial features
        if (l.removedBy == "short" || l.removedBy == "faint") c = cv::Vec3b(0, 140, 255);  // orange
        else if (l.removedBy == "excluded" || l.removedBy == "outside-face") c = cv::Vec3b(160, 160, 160);
        for (const auto& p : l.points) put(p, c);
    }
    for (const auto& l : r.keptLines)
        for (const auto& p : l.points) put(p, cv::Vec3b(0, 230, 0));  // green
    if (!r.features.labels.empty()) {
        for (int f = 1; f <= 4; ++f) {
            std::vector<std::vector<cv::Point>> contours;
            cv::findContours(r.features.labels == f, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
            cv::drawContours(out, contours, -1, cv::Scalar(200, 0, 200), 1, cv::LINE_AA);
        }
        std::vector<std::vector<cv::Point>> face;
        cv::findContours(r.features.face.clone(), face, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
        cv::drawContours(out, face, -1, cv::Scalar(120, 120, 0), 1, cv::LINE_AA);
    }
    if (r.landmarks.found())
        for (const auto& p : r.landmarks.points)
            cv::circle(out, cv::Point(cvRound(p.x), cvRound(p.y)), thick + 1, cv::Scalar(255, 255, 0), cv::FILLED, cv::LINE_AA);
    for (const auto& g : r.regions)
        cv::rectangle(out, g.box, g.source == "user" ? cv::Scalar(255, 90, 0) : cv::Scalar(0, 230, 255), thick);
    // Legend.
    const double fs = 0.4 * scale;
    const int lineH = static_cast<int>(16 * scale);
    if (H > 2 * lineH && W > 40) {
        const std::string s1 = "green kept  red feature  orange short/faint  blue edges  yellow region  cyan landmarks";
        cv::rectangle(out, cv::Rect(0, 0, W, 2 * lineH + 4), cv::Scalar(0, 0, 0), cv::FILLED);
        cv::putText(out, s1, cv::Point(4, lineH - 3), cv::FONT_HERSHEY_SIMPLEX, fs, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
        std::ostringstream s2;
        s2.precision(3);
        s2 << r.regions.size() << " regions, " << r.keptLines.size() << " kept / " << r.removedLines.size() << " removed lines, eps "
           << r.edges.epsilon;
        if (!r.reason.empty()) s2 << "; " << r.reason;
        cv::putText(out, s2.str(), cv::Point(4, 2 * lineH - 1), cv::FONT_HERSHEY_SIMPLEX, fs, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
    }
    return out;
}

}  // namespace wrinkle
