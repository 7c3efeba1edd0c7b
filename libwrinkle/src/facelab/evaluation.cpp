// Ground-truth scoring of pipeline outputs on face-lab cases (see evaluation.hpp).
#include "wrinkle/geometry/rigid_align.hpp"
#include "wrinkle/facelab/evaluation.hpp"
#include "wrinkle/render/height_colours.hpp"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "wrinkle/displace/wrinkle_displacement.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/geometry/uv_raster.hpp"

namespace wrinkle {

namespace {

std::string fmt(const char* f, double a) {
    char b[64];
    std::snprintf(b, sizeof b, f, a);
    return b;
}

std::vector<std::string> splitCsv(const std::string& line, char sep = ',') {
    std::vector<std::string> out;
    std::string item;
    std::stringstream ss(line);
    while (std::getline(ss, item, sep)) {
        while (!item.empty() && (item.back() == '\r' || item.back() == ' ')) item.pop_back();
        out.push_back(item);
    }
    return out;
}

double toNumber(const std::string& text, const std::string& path, int line) {
    try {
        size_t used = 0;
        const double v = std::stod(text, &used);
        if (used == text.size() && std::isfinite(v)) return v;
    } catch (const std::exception&) {
    }
    throw InvalidInputError(fileMessage(path, "line " + std::to_string(line) + ": bad number '" + text + "'"));
}

std::vector<std::string> readLines(const std::string& path) {
    std::ifstream is(path);
    if (!is) throw IoError(fileMessage(path, "cannot open"));
    std::vector<std::string> lines;
    std::string l;
    while (std::getline(is, l)) lines.push_back(l);
    return lines;
}

Pose poseFrom(double tx, double ty, double tz, const Eigen::Quaterniond& q) {
    Pose p = Pose::Identity();
    p.linear() = q.normalized().toRotationMatrix();
    p.translation() = Eigen::Vector3d(tx, ty, tz);
    return p;
}

double percentile(std::vector<double> v, double q) {
    if (v.empty()) return 0;
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size())))];
}

}  // namespace

FaceMesh capturedMesh(const Rig& rig, const Eigen::VectorXd& weights) {
    if (weights.size() != rig.numShapes())
        throw InvalidInputError("capturedMesh: " + std::to_string(weights.size()) + " weights for a rig of " +
                                std::to_string(rig.numShapes()) + " shapes");
    FaceMesh m = rig.neutral;
    m.vertices = rig.reconstruct(weights);
    updateNormals(m);
    return m;
}

Camera captureCamera(const CaptureFrame& frame) {
    Camera c;
    c.intrinsics = frame.intrinsics;
    c.worldToCamera = frame.headPose;
    return c;
}

cv::Mat captureWrinkleHeight(const Rig& rig, const Eigen::VectorXd& weights, const CaptureOptions& options) {
    if (!options.wrinkles) return cv::Mat();
    return composeWrinkleHeight(*options.wrinkles, wrinkleActivation(rig.names, weights, options.wrinkleRestAmplitude));
}

cv::Mat heightInImage(const FaceMesh& mesh, const RenderResult& clean, const cv::Mat& uvHeightMm) {
    if (!mesh.hasUvs()) throw InvalidInputError("heightInImage: the mesh has no UVs");
    if (uvHeightMm.empty() || uvHeightMm.type() != CV_32F)
        throw InvalidInputError("heightInImage: the UV height image must be non-empty CV_32F");
    if (clean.triangleId.type() != CV_32S || clean.barycentric.type() != CV_32FC3 ||
        clean.triangleId.size() != clean.barycentric.size())
        throw InvalidInputError("heightInImage: the render has no triangle-id / barycentric buffers");
    cv::Mat out(clean.triangleId.size(), CV_32F, cv::Scalar(0));
    for (int y = 0; y < out.rows; ++y)
        for (int x = 0; x < out.cols; ++x) {
            const int t = clean.triangleId.at<int>(y, x);
            if (t < 0) continue;
            if (t >= mesh.numTriangles()) throw InvalidInputError("heightInImage: triangle id beyond the mesh");
            const cv::Vec3f b = clean.barycentric.at<cv::Vec3f>(y, x);
            Eigen::Vector2d uv = Eigen::Vector2d::Zero();
            for (int k = 0; k < 3; ++k) uv += double(b[k]) * mesh.uvs.row(mesh.uvTriangles(t, k)).transpose();
            const Eigen::Vector2d tx = uvToTexel(uv, uvHeightMm.cols, uvHeightMm.rows);
            const double h = sampleBilinear(uvHeightMm, std::clamp(tx.x(), 0.0, uvHeightMm.cols - 1.0),
                                            std::clamp(tx.y(), 0.0, uvHeightMm.rows - 1.0));
            out.at<float>(y, x) = std::isfinite(h) ? static_cast<float>(h) : 0.0f;
        }
    return out;
}

std::string HeightComparison::report() const {
    std::ostringstream os;
    os << "height vs truth over " << pixels << " px: correlation " << fmt("%.3f", correlation) << ", RMSE "
       << fmt("%.3f", rmseMm) << " mm (zero height, i.e. no wrinkles: " << fmt("%.3f", baselineRmseMm) << " mm), RMS synthesized "
       << fmt("%.3f", synthRmsMm) << " vs true " << fmt("%.3f", trueRmsMm) << " mm, best gain " << fmt("%.2f", gain)
       << "; " << fmt("%.1f", 100.0 * furrowCoverage) << " % of " << furrowPixels << " true furrow px inside the mask";
    return os.str();
}

nlohmann::json HeightComparison::toJson() const {
    return {{"pixels", pixels},           {"correlation", correlation}, {"rmseMm", rmseMm},
            {"baselineRmseMm", baselineRmseMm}, {"synthRmsMm", synthRmsMm}, {"trueRmsMm", trueRmsMm},
            {"gain", gain},               {"furrowPixels", furrowPixels}, {"furrowCoverage", furrowCoverage}};
}

HeightComparison compareHeights(const cv::Mat& synthMm, const cv::Mat& trueMm, const cv::Mat& mask, double furrowMm) {
    if (synthMm.empty() || trueMm.empty()) throw InvalidInputError("compareHeights: empty height image");
    if (synthMm.type() != CV_32F || trueMm.type() != CV_32F) throw InvalidInputError("compareHeights: heights must be CV_32F");
    if (synthMm.size() != trueMm.size())
        throw InvalidInputError("compareHeights: synthesized height is " + std::to_string(synthMm.cols) + "x" +
                                std::to_string(synthMm.rows) + " but the truth is " + std::to_string(trueMm.cols) + "x" +
                                std::to_string(trueMm.rows));
    if (!mask.empty() && (mask.size() != synthMm.size() || (mask.type() != CV_8U && mask.type() != CV_32F)))
        throw InvalidInputError("compareHeights: the mask must be CV_8U or CV_32F of the heights' size");
    if (!(furrowMm > 0)) throw InvalidInputError("compareHeights: furrowMm must be > 0");
    HeightComparison c;
    double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0, sdd = 0;
    int furrowIn = 0;
    for (int y = 0; y < synthMm.rows; ++y)
        for (int x = 0; x < synthMm.cols; ++x) {
            const bool in = mask.empty() || (mask.type() == CV_8U ? mask.at<uchar>(y, x) != 0 : mask.at<float>(y, x) != 0);
            const double a = synthMm.at<float>(y, x), b = trueMm.at<float>(y, x);
            if (std::isfinite(b) && b < -furrowMm) {
                ++c.furrowPixels;
                furrowIn += in;
            }
            if (!in || !std::isfinite(a) || !std::isfinite(b)) continue;
            ++c.pixels;
            sx += a, sy += b, sxx += a * a, syy += b * b, sxy += a * b, sdd += (a - b) * (a - b);
        }
    c.furrowCoverage = c.furrowPixels ? double(furrowIn) / c.furrowPixels : 0.0;
    if (c.pixels == 0) return c;
    const double n = c.pixels;
    c.rmseMm = std::sqrt(sdd / n);
    c.baselineRmseMm = c.trueRmsMm = std::sqrt(syy / n);
    c.synthRmsMm = std::sqrt(sxx / n);
    c.gain = sxx > 0 ? sxy / sxx : 0.0;
    const double vx = sxx / n - (sx / n) * (sx / n), vy = syy / n - (sy / n) * (sy / n);
    c.correlation = vx > 0 && vy > 0 ? (sxy / n - sx * sy / (n * n)) / std::sqrt(vx * vy) : 0.0;
    return c;
}

cv::Mat heightComparisonPicture(const cv::Mat& photo, const cv::Mat& trueMm, const cv::Mat& synthMm,
                                const cv::Mat& rendered, cv::Rect crop, int tileHeight) {
    if (photo.type() != CV_8UC3 || trueMm.type() != CV_32F || synthMm.type() != CV_32F ||
        (!rendered.empty() && rendered.type() != CV_8UC3))
        throw InvalidInputError("heightComparisonPicture: photo/rendered must be CV_8UC3, heights CV_32F");
    if (photo.size() != trueMm.size() || synthMm.size() != trueMm.size() ||
        (!rendered.empty() && rendered.size() != trueMm.size()))
        throw InvalidInputError("heightComparisonPicture: the images differ in size");
    if (tileHeight < 16) throw InvalidInputError("heightComparisonPicture: tileHeight must be >= 16");
    if (crop.area() == 0) {
        const cv::Mat nz = trueMm != 0;
        crop = cv::countNonZero(nz) ? cv::boundingRect(nz) : cv::Rect(0, 0, photo.cols, photo.rows);
    }
    crop &= cv::Rect(0, 0, photo.cols, photo.rows);
    if (crop.area() == 0) throw InvalidInputError("heightComparisonPicture: empty crop");
    std::vector<double> mags;
    for (int y = crop.y; y < crop.br().y; ++y)
        for (int x = crop.x; x < crop.br().x; ++x)
            if (const float h = trueMm.at<float>(y, x); h != 0 && std::isfinite(h)) mags.push_back(std::abs(h));
    const double range = std::max(1e-3, percentile(mags, 0.995));
    auto colour = [&](const cv::Mat& h) { return heightColours(h(crop), range); };
    const double s = double(tileHeight) / crop.height;
    const cv::Size tile(std::max(1, int(std::lround(crop.width * s))), tileHeight);
    auto labelled = [&](cv::Mat img, const std::string& text) {
        cv::resize(img, img, tile, 0, 0, s < 1 ? cv::INTER_AREA : cv::INTER_LINEAR);
        cv::putText(img, text, {6, 18}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(255, 255, 255), 2, cv::LINE_AA);
        cv::putText(img, text, {6, 18}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(20, 20, 20), 1, cv::LINE_AA);
        return img;
    };
    std::vector<cv::Mat> tiles{labelled(photo(crop).clone(), "photo"), labelled(colour(trueMm), "true height"),
                               labelled(colour(synthMm), "synthesized height")};
    if (!rendered.empty()) tiles.push_back(labelled(rendered(crop).clone(), "wrinkled mesh"));
    cv::Mat row;
    cv::hconcat(tiles, row);
    return row;
}

namespace {
// The data rows of a CSV file after its header (blank lines skipped), each checked to
// have the header's field count; `line` is 1-based, for messages.
struct CsvRow {
    std::vector<std::string> fields;
    int line = 0;
};
std::vector<CsvRow> dataRows(const std::vector<std::string>& lines, const std::string& path, size_t fields) {
    std::vector<CsvRow> rows;
    for (size_t i = 1; i < lines.size(); ++i) {
        if (lines[i].find_first_not_of(" \r\t") == std::string::npos) continue;
        CsvRow r{splitCsv(lines[i]), static_cast<int>(i + 1)};
        if (r.fields.size() != fields)
            throw InvalidInputError(fileMessage(path, "line " + std::to_string(r.line) + ": " + std::to_string(r.fields.size()) +
                                                          " fields, the header has " + std::to_string(fields)));
        rows.push_back(std::move(r));
    }
    return rows;
}

Eigen::MatrixXd rowsToMatrix(const std::vector<std::vector<double>>& rows, size_t cols) {
    Eigen::MatrixXd m(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(cols));
    for (size_t r = 0; r < rows.size(); ++r)
        for (size_t k = 0; k < cols; ++k) m(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(k)) = rows[r][k];
    return m;
}

}  // namespace

WeightTrack readTrackingCsv(const std::string& path) {
    const auto lines = readLines(path);
    if (lines.empty()) throw InvalidInputError(fileMessage(path, "empty file"));
    const auto head = splitCsv(lines[0]);
    const std::vector<std::string> fixed{"frame", "timestamp", "tx", "ty", "tz", "qw", "qx", "qy", "qz"};
    if (head.size() < fixed.size() + 1 || !std::equal(fixed.begin(), fixed.end(), head.begin()) || head.back() != "status")
        throw InvalidInputError(fileMessage(path, "line 1: expected 'frame,timestamp,tx,ty,tz,qw,qx,qy,qz,<names>,status'"));
    WeightTrack t;
    t.names.assign(head.begin() + fixed.size(), head.end() - 1);
    const int ns = static_cast<int>(t.names.size());
    std::vector<std::vector<double>> rows;
    for (const CsvRow& row : dataRows(lines, path, head.size())) {
        const auto& f = row.fields;
        std::vector<double> v(f.size() - 1);
        for (size_t k = 1; k + 1 < f.size(); ++k) v[k] = toNumber(f[k], path, row.line);
        t.timestamps.push_back(v[1]);
        t.poses.push_back(poseFrom(v[2], v[3], v[4], Eigen::Quaterniond(v[5], v[6], v[7], v[8])));
        t.status.push_back(f.back());
        rows.emplace_back(v.begin() + fixed.size(), v.begin() + fixed.size() + ns);
    }
    t.weights = rowsToMatrix(rows, static_cast<size_t>(ns));
    return t;
}

WeightTrack readSequenceTruth(const std::string& dir) {
    const std::string path = dir + "/weights.csv";
    const auto lines = readLines(path);
    if (lines.empty()) throw InvalidInputError(fileMessage(path, "empty file"));
    const auto head = splitCsv(lines[0]);
    if (head.empty() || head[0] != "timestamp")
        throw InvalidInputError(fileMessage(path, "line 1: expected 'timestamp,<names>...'"));
    WeightTrack t;
    t.names.assign(head.begin() + 1, head.end());
    std::vector<std::vector<double>> rows;
    for (const CsvRow& row : dataRows(lines, path, head.size())) {
        std::vector<double> v;
        for (const auto& f : row.fields) v.push_back(toNumber(f, path, row.line));
        t.timestamps.push_back(v[0]);
        rows.emplace_back(v.begin() + 1, v.end());
    }
    t.weights = rowsToMatrix(rows, t.names.size());

    std::ifstream probe(dir + "/groundtruth.txt");
    if (probe) {
        const std::string gpath = dir + "/groundtruth.txt";
        std::map<double, Pose> byTime;
        const auto gl = readLines(gpath);
        for (size_t i = 0; i < gl.size(); ++i) {
            if (gl[i].empty() || gl[i][0] == '#') continue;
            std::vector<std::string> f;
            std::stringstream ss(gl[i]);
            std::string w;
            while (ss >> w) f.push_back(w);
            if (f.empty()) continue;
            const int ln = static_cast<int>(i + 1);
            if (f.size() != 8) throw InvalidInputError(fileMessage(gpath, "line " + std::to_string(ln) + ": expected 8 fields"));
            std::vector<double> v;
            for (const auto& s : f) v.push_back(toNumber(s, gpath, ln));
            byTime[v[0]] = poseFrom(v[1], v[2], v[3], Eigen::Quaterniond(v[7], v[4], v[5], v[6]));
        }
        if (byTime.size() == t.timestamps.size()) {
            for (double ts : t.timestamps) {
                auto it = byTime.lower_bound(ts - 1e-6);
                if (it == byTime.end() || std::abs(it->first - ts) > 1e-6) {
                    t.poses.clear();
                    break;
                }
                t.poses.push_back(it->second);
            }
        }
    }
    return t;
}

std::string TrackComparison::report() const {
    std::ostringstream os;
    os << "weights vs truth over " << frames << " frames x " << shapes << " shapes: mean |error| "
       << fmt("%.4f", meanAbsWeight) << " (a still face: " << fmt("%.4f", baselineMeanAbsWeight) << "), RMS "
       << fmt("%.4f", rmsWeight) << ", 95th " << fmt("%.4f", p95AbsWeight) << ", max " << fmt("%.3f", maxAbsWeight);
    if (poseFrames > 0)
        os << "; head pose over " << poseFrames << " frames: rotation mean " << fmt("%.2f", meanRotationDeg) << " deg (max "
           << fmt("%.2f", maxRotationDeg) << "), translation mean " << fmt("%.2f", meanTranslationMm) << " mm (max "
           << fmt("%.2f", maxTranslationMm) << ")";
    if (!perShapeMeanAbs.empty() && perShapeMeanAbs.size() <= 20) {
        os << "\n  mean |error| per shape:";
        for (const auto& [n, e] : perShapeMeanAbs) os << " " << n << " " << fmt("%.3f", e);
    }
    return os.str();
}

nlohmann::json TrackComparison::toJson() const {
    nlohmann::json per = nlohmann::json::object();
    for (const auto& [n, e] : perShapeMeanAbs) per[n] = e;
    return {{"frames", frames},
            {"shapes", shapes},
            {"meanAbsWeight", meanAbsWeight},
            {"rmsWeight", rmsWeight},
            {"p95AbsWeight", p95AbsWeight},
            {"maxAbsWeight", maxAbsWeight},
            {"baselineMeanAbsWeight", baselineMeanAbsWeight},
            {"perShapeMeanAbs", per},
            {"poseFrames", poseFrames},
            {"meanRotationDeg", meanRotationDeg},
            {"maxRotationDeg", maxRotationDeg},
            {"meanTranslationMm", meanTranslationMm},
            {"maxTranslationMm", maxTranslationMm}};
}

TrackComparison compareTracks(const WeightTrack& tracked, const WeightTrack& truth, double timeToleranceS,
                              bool trackedOnly) {
    // Shape columns: truth name -> tracked column.
    std::vector<std::pair<int, int>> cols;
    for (size_t k = 0; k < truth.names.size(); ++k) {
        const auto it = std::find(tracked.names.begin(), tracked.names.end(), truth.names[k]);
        if (it != tracked.names.end()) cols.emplace_back(static_cast<int>(k), static_cast<int>(it - tracked.names.begin()));
    }
    if (cols.empty()) throw InvalidInputError("compareTracks: no shape name in common");
    std::vector<std::pair<int, int>> frames;  // (tracked row, truth row)
    for (size_t i = 0; i < tracked.timestamps.size(); ++i) {
        if (trackedOnly && i < tracked.status.size() && tracked.status[i] != "ok" && tracked.status[i] != "init") continue;
        const auto it = std::lower_bound(truth.timestamps.begin(), truth.timestamps.end(), tracked.timestamps[i] - timeToleranceS);
        if (it != truth.timestamps.end() && std::abs(*it - tracked.timestamps[i]) <= timeToleranceS)
            frames.emplace_back(static_cast<int>(i), static_cast<int>(it - truth.timestamps.begin()));
    }
    if (frames.empty()) {
        int good = 0;
        for (const auto& st : tracked.status) good += st == "ok" || st == "init";
        throw InvalidInputError("compareTracks: no frame to compare: " + std::to_string(tracked.timestamps.size()) +
                                " tracked frames, " + std::to_string(trackedOnly ? good : int(tracked.timestamps.size())) +
                                " of them usable (status ok/init), none at a truth timestamp");
    }
    TrackComparison c;
    c.frames = static_cast<int>(frames.size());
    c.shapes = static_cast<int>(cols.size());
    std::vector<double> errs;
    std::vector<double> perShape(cols.size(), 0.0);
    double base = 0, sq = 0;
    for (const auto& [ti, gi] : frames)
        for (size_t k = 0; k < cols.size(); ++k) {
            const double g = truth.weights(gi, cols[k].first), e = std::abs(tracked.weights(ti, cols[k].second) - g);
            errs.push_back(e);
            perShape[k] += e;
            sq += e * e;
            base += std::abs(g);
        }
    const double n = static_cast<double>(errs.size());
    for (double e : errs) c.meanAbsWeight += e / n;
    c.rmsWeight = std::sqrt(sq / n);
    c.baselineMeanAbsWeight = base / n;
    c.maxAbsWeight = *std::max_element(errs.begin(), errs.end());
    c.p95AbsWeight = percentile(errs, 0.95);
    for (size_t k = 0; k < cols.size(); ++k) c.perShapeMeanAbs.emplace_back(truth.names[cols[k].first], perShape[k] / c.frames);
    for (const auto& [ti, gi] : frames) {
        if (static_cast<size_t>(ti) >= tracked.poses.size() || static_cast<size_t>(gi) >= truth.poses.size()) continue;
        const Pose& a = tracked.poses[ti];
        const Pose& b = truth.poses[gi];
        const double ang = Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle() * 180.0 / M_PI;
        const double tr = (a.translation() - b.translation()).norm() * 1000.0;
        ++c.poseFrames;
        c.meanRotationDeg += ang;
        c.meanTranslationMm += tr;
        c.maxRotationDeg = std::max(c.maxRotationDeg, ang);
        c.maxTranslationMm = std::max(c.maxTranslationMm, tr);
    }
    if (c.poseFrames) {
        c.meanRotationDeg /= c.poseFrames;
        c.meanTranslationMm /= c.poseFrames;
    }
    return c;
}

std::string RigComparison::report() const {
    std::ostringstream os;
    os << "rig vs truth" << (aligned ? " (rigidly aligned)" : "") << ":\n";
    for (const auto& [n, e] : shapes) os << "  " << n << ": " << e.report() << "\n";
    os << "  worst shape: mean " << fmt("%.3f", worstMeanMm) << " mm, 95th " << fmt("%.3f", worstP95Mm) << " mm";
    return os.str();
}

nlohmann::json RigComparison::toJson() const {
    nlohmann::json s = nlohmann::json::array();
    for (const auto& [n, e] : shapes)
        s.push_back({{"name", n}, {"meanMm", e.meanMm}, {"p95Mm", e.p95Mm}, {"maxMm", e.maxMm}, {"vertices", e.vertices}});
    return {{"shapes", s}, {"worstMeanMm", worstMeanMm}, {"worstP95Mm", worstP95Mm}, {"aligned", aligned}};
}

RigComparison compareRigs(const Rig& built, const Rig& truth, bool alignRigid) {
    if (built.numVertices() != truth.numVertices())
        throw InvalidInputError("compareRigs: the built rig has " + std::to_string(built.numVertices()) +
                                " vertices, the truth " + std::to_string(truth.numVertices()));
    const double mm = millimetresPerUnit(truth.neutral.units);
    const std::vector<int> eval = faceEvaluationVertices(truth);
    Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
    Eigen::RowVector3d t = Eigen::RowVector3d::Zero();
    if (alignRigid && eval.size() >= 3) {
        Eigen::MatrixX3d A(eval.size(), 3), B(eval.size(), 3);
        for (size_t i = 0; i < eval.size(); ++i) {
            A.row(static_cast<Eigen::Index>(i)) = built.neutral.vertices.row(eval[i]);
            B.row(static_cast<Eigen::Index>(i)) = truth.neutral.vertices.row(eval[i]);
        }
        const Eigen::Isometry3d T = rigidAlign(A, B);
        R = T.linear();
        t = T.translation().transpose();
    }
    auto place = [&](const Eigen::MatrixX3d& X) -> Eigen::MatrixX3d { return (X * R.transpose()).rowwise() + t; };
    RigComparison c;
    c.aligned = alignRigid;
    c.shapes.emplace_back("neutral", vertexError(place(built.neutral.vertices), truth.neutral.vertices, eval, mm));
    for (int i = 0; i < built.numShapes(); ++i) {
        const int k = truth.find(built.names[i]);
        if (k < 0) continue;
        c.shapes.emplace_back(built.names[i], vertexError(place(built.neutral.vertices + built.deltas[i]),
                                                          truth.neutral.vertices + truth.deltas[k], eval, mm));
    }
    for (const auto& [n, e] : c.shapes) {
        c.worstMeanMm = std::max(c.worstMeanMm, e.meanMm);
        c.worstP95Mm = std::max(c.worstP95Mm, e.p95Mm);
    }
    return c;
}

}  // namespace wrinkle
