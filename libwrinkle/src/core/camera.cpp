#include "wrinkle/camera.hpp"

#include <cmath>
#include <nlohmann/json.hpp>

#include "wrinkle/error.hpp"

namespace wrinkle {

Intrinsics Intrinsics::scaled(double s) const {
    Intrinsics k = *this;
    k.fx *= s;
    k.fy *= s;
    // Pixel centres at integers: centre c maps to (c + 0.5) * s - 0.5.
    k.cx = (cx + 0.5) * s - 0.5;
    k.cy = (cy + 0.5) * s - 0.5;
    k.width = static_cast<int>(std::lround(width * s));
    k.height = static_cast<int>(std::lround(height * s));
    return k;
}

bool Camera::projectWorld(const Eigen::Vector3d& world, Eigen::Vector2d& pixel, double* depth) const {
    const Eigen::Vector3d p = worldToCamera * world;
    if (depth) *depth = p.z();
    if (p.z() <= 0) return false;
    pixel = intrinsics.project(p);
    return true;
}

nlohmann::json toJson(const Intrinsics& k) {
    return {{"fx", k.fx}, {"fy", k.fy}, {"cx", k.cx}, {"cy", k.cy}, {"width", k.width}, {"height", k.height}};
}

nlohmann::json toJson(const Camera& c) {
    nlohmann::json j = toJson(c.intrinsics);
    const Eigen::Matrix3d R = c.worldToCamera.linear();
    std::vector<double> r(9);
    for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 3; ++k) r[i * 3 + k] = R(i, k);
    const Eigen::Vector3d t = c.worldToCamera.translation();
    j["rotation"] = r;
    j["translation"] = {t.x(), t.y(), t.z()};
    return j;
}

namespace {
double number(const nlohmann::json& j, const char* key, const std::string& what) {
    if (!j.is_object() || !j.contains(key)) throw InvalidInputError(what + ": missing '" + key + "'");
    if (!j[key].is_number()) throw InvalidInputError(what + ": '" + key + "' is not a number");
    const double v = j[key].get<double>();
    if (!std::isfinite(v)) throw InvalidInputError(what + ": '" + key + "' is not finite");
    return v;
}
}  // namespace

Intrinsics intrinsicsFromJson(const nlohmann::json& j, const std::string& what) {
    Intrinsics k;
    k.fx = number(j, "fx", what);
    k.fy = number(j, "fy", what);
    k.cx = number(j, "cx", what);
    k.cy = number(j, "cy", what);
    k.width = static_cast<int>(number(j, "width", what));
    k.height = static_cast<int>(number(j, "height", what));
    if (k.fx <= 0 || k.fy <= 0) throw InvalidInputError(what + ": focal lengths must be positive");
    if (k.width <= 0 || k.height <= 0) throw InvalidInputError(what + ": image size must be positive");
    return k;
}

Camera cameraFromJson(const nlohmann::json& j, const std::string& what) {
    Camera c;
    c.intrinsics = intrinsicsFromJson(j, what);
    if (j.contains("rotation")) {
        const auto& r = j["rotation"];
        if (!r.is_array() || r.size() != 9) throw InvalidInputError(what + ": 'rotation' must be 9 numbers (row-major 3x3)");
        Eigen::Matrix3d R;
        for (int i = 0; i < 9; ++i) {
            if (!r[i].is_number()) throw InvalidInputError(what + ": 'rotation' must be numbers");
            R(i / 3, i % 3) = r[i].get<double>();
        }
        if (!R.allFinite() || (R * R.transpose() - Eigen::Matrix3d::Identity()).norm() > 1e-4 || R.determinant() < 0)
            throw InvalidInputError(what + ": 'rotation' is not a rotation matrix");
        c.worldToCamera.linear() = R;
    }
    if (j.contains("translation")) {
        const auto& t = j["translation"];
        if (!t.is_array() || t.size() != 3) throw InvalidInputError(what + ": 'translation' must be 3 numbers");
        for (int i = 0; i < 3; ++i) {
            if (!t[i].is_number() || !std::isfinite(t[i].get<double>()))
                throw InvalidInputError(what + ": 'translation' must be finite numbers");
            c.worldToCamera.translation()(i) = t[i].get<double>();
        }
    }
    return c;
}

}  // namespace wrinkle
