// Detection benchmark (issue 5): recall / precision on face-lab renders with known
// wrinkles (identity, expression, light, exposure +-1 stop, noise), against the
// paper's single-threshold rule as the in-run baseline; and timing on 640x480 and
// 1920x1080 images split into landmarks (dlib) and the rest of the detection.
// Run: build/tests/bench/detect_bench [cases=24] [--diagnose [DIR]] (DIR: overlays with truth boxes)
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cctype>
#include <filesystem>
#include <map>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "detect_facelab_cases.hpp"
#include "detect_fixtures.hpp"
#include "test_support.hpp"
#include "wrinkle/config.hpp"
#include "wrinkle/detect/detection_score.hpp"
#include "wrinkle/detect/regions_io.hpp"
#include "wrinkle/detect/wrinkle_regions.hpp"
#include "wrinkle/io/image_io.hpp"

using namespace wrinkle;
using Clock = std::chrono::steady_clock;

namespace {

double seconds(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0.0 : v[v.size() / 2];
}

struct Totals {
    double recall = 0, precision = 0, mask = 0;
    int found = 0, wrinkles = 0, n = 0;
    void add(const DetectionScore& r, const DetectionScore& p) {
        recall += r.recall;
        precision += p.precision;
        mask += p.maskPrecision;
        found += r.found;
        wrinkles += r.wrinkles;
        ++n;
    }
};

// Where precision and recall are lost (--diagnose DIR): false region area by kind
// (a region with almost nothing true in it vs. the empty part of a region that holds
// a wrinkle) and by the landmark group nearest the region's centre; missed wrinkles
// by family and by what happened along their centre line.
struct Diagnosis {
    std::map<std::string, double> falseArea;  // "empty/<group>" or "partial/<group>"
    std::map<std::string, int> emptyRegions;
    double totalArea = 0;
    std::map<std::string, int> missed, truthByFamily;  // family -> count
    std::map<std::string, int> missedWhy;              // cause -> count
    std::map<std::string, std::vector<double>> contrast;  // "found"/"missed" -> noise-free contrast (8-bit levels)
    std::map<std::string, std::vector<double>> lineFeature;  // "true/<feature>", "false/<feature>" over kept lines
};

std::string nearestGroup(const FaceLandmarks& lm, cv::Point2f c) {
    static const std::pair<int, const char*> groups[] = {{0, "jaw"}, {17, "brows"}, {27, "nose"}, {36, "eyes"}, {48, "mouth"}, {68, ""}};
    double best = 1e30;
    std::string name;
    for (int g = 0; g + 1 < 6; ++g)
        for (int i = groups[g].first; i < groups[g + 1].first; ++i) {
            const double d = cv::norm(lm.points[static_cast<size_t>(i)] - c);
            if (d < best) { best = d; name = groups[g].second; }
        }
    const float browTop = std::min(lm.points[19].y, lm.points[24].y);
    if (c.y < browTop) return "forehead";
    return name;
}

void diagnose(const test::FaceLabCase& c, const DetectResult& r, Diagnosis& d, const std::string& dir, int index) {
    const cv::Size size = c.image.size();
    const cv::Rect image(0, 0, size.width, size.height);
    cv::Mat truthArea = cv::Mat::zeros(size, CV_8U);
    for (const auto& t : test::allWrinkles(c)) {
        const cv::Rect b = cv::Rect(t.box.x - 5, t.box.y - 5, t.box.width + 10, t.box.height + 10) & image;
        truthArea(b).setTo(255);
    }
    cv::Mat covered = cv::Mat::zeros(size, CV_8U);
    for (const auto& g : r.regions) {
        if (g.source != "auto") continue;
        const cv::Mat inBox = truthArea(g.box);
        cv::Mat fresh = covered(g.box) == 0;  // count each pixel once
        const double area = cv::countNonZero(fresh);
        const double onTruth = cv::countNonZero(fresh & inBox);
        covered(g.box).setTo(255);
        d.totalArea += area;
        const std::string group = nearestGroup(c.landmarks, (g.box.tl() + g.box.br()) * 0.5);
        const bool empty = onTruth < 0.1 * area;
        d.falseArea[(empty ? "empty/" : "partial/") + group] += area - onTruth;
        if (empty) d.emptyRegions[group]++;
    }
    // Kept lines on / off the truth: shape and contrast features.
    for (const auto& l : r.keptLines) {
        int on = 0;
        for (const auto& p : l.points) on += truthArea.at<uchar>(p) ? 1 : 0;
        const std::string cls = 2 * on >= l.length() ? "true/" : "false/";
        double mx = 0, my = 0;
        for (const auto& p : l.points) { mx += p.x; my += p.y; }
        mx /= l.length();
        my /= l.length();
        double cxx = 0, cyy = 0, cxy = 0;
        for (const auto& p : l.points) {
            cxx += (p.x - mx) * (p.x - mx);
            cyy += (p.y - my) * (p.y - my);
            cxy += (p.x - mx) * (p.y - my);
        }
        const double tr = cxx + cyy, det = cxx * cyy - cxy * cxy;
        const double l1 = 0.5 * tr + std::sqrt(std::max(0.0, 0.25 * tr * tr - det)), l2 = std::max(1e-9, tr - l1);
        d.lineFeature[cls + "elongation"].push_back(std::sqrt(l1 / l2));
        d.lineFeature[cls + "px-per-extent"].push_back(l.length() / l.extent);
        d.lineFeature[cls + "strength/eps"].push_back(l.meanStrength / r.edges.epsilon);
        d.lineFeature[cls + "contrast"].push_back(l.contrast);
        d.lineFeature[cls + "extent/min"].push_back(l.extent / r.minLineLengthUsed);
    }
    // Missed wrinkles: what lies near their centre line (3 px)?
    auto near = [&](const cv::Mat& m) {
        cv::Mat out;
        cv::dilate(m, out, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(7, 7)));
        return out;
    };
    cv::Mat edges = near(r.edges.edges != 0), kept = cv::Mat::zeros(size, CV_8U);
    std::map<std::string, cv::Mat> removed;
    for (const auto& l : r.keptLines)
        for (const auto& p : l.points) kept.at<uchar>(p) = 255;
    for (const auto& l : r.removedLines) {
        cv::Mat& m = removed[l.removedBy];
        if (m.empty()) m = cv::Mat::zeros(size, CV_8U);
        for (const auto& p : l.points) m.at<uchar>(p) = 255;
    }
    kept = near(kept);
    for (auto& [k, m] : removed) m = near(m);
    cv::Mat overlay = dir.empty() ? cv::Mat() : drawDetectOverlay(c.image, r);
    for (size_t k = 0; k < c.truth.size(); ++k) {
        const auto& t = c.truth[k];
        d.truthByFamily[c.truthFamily[k]]++;
        int visible = 0, inside = 0, e = 0, kp = 0;
        std::map<std::string, int> rem;
        for (const auto& p : t.centreline) {
            const cv::Point q(cvRound(p.x), cvRound(p.y));
            if (!image.contains(q)) continue;
            ++visible;
            inside += covered.at<uchar>(q) ? 1 : 0;
            e += edges.at<uchar>(q) ? 1 : 0;
            kp += kept.at<uchar>(q) ? 1 : 0;
            for (auto& [why, m] : removed) rem[why] += m.at<uchar>(q) ? 1 : 0;
        }
        if (!overlay.empty()) cv::rectangle(overlay, t.box, cv::Scalar(255, 255, 255), 1);
        const double contrast = k < c.truthContrast.size() ? c.truthContrast[k] : -1;
        const bool hit = inside >= 0.5 * visible;
        if (visible > 0) d.contrast[hit ? "found" : "missed"].push_back(contrast);
        if (visible == 0 || hit) continue;
        d.missed[c.truthFamily[k]]++;
        std::string why = "no-edges";
        if (e >= 0.5 * visible) {
            why = "edges-not-lines";
            int most = 0;
            for (const auto& [w, n] : rem)
                if (n > most && n >= 0.3 * visible) { most = n; why = "removed-" + w; }
            if (kp >= 0.3 * visible) why = "kept-partly";
        }
        d.missedWhy[c.truthFamily[k] + "/" + why]++;
        std::printf("    missed %-10s contrast %4.1f cover %.2f edges %.2f kept %.2f box %dx%d at (%d,%d) -> %s\n", c.truthFamily[k].c_str(), contrast,
                    double(inside) / visible, double(e) / visible, double(kp) / visible, t.box.width, t.box.height, t.box.x,
                    t.box.y, why.c_str());
        if (!overlay.empty())
            for (const auto& p : t.centreline) {
                const cv::Point q(cvRound(p.x), cvRound(p.y));
                if (image.contains(q)) overlay.at<cv::Vec3b>(q) = cv::Vec3b(255, 0, 255);
            }
    }
    if (!overlay.empty()) writeImage(dir + "/case" + std::to_string(index) + ".png", overlay);
}

void printDiagnosis(const Diagnosis& d) {
    std::printf("\n# diagnosis: false region area (share of all auto-region area), by kind/nearest landmark group\n");
    std::vector<std::pair<double, std::string>> v;
    double all = 0;
    for (const auto& [k, a] : d.falseArea) { v.emplace_back(a, k); all += a; }
    std::sort(v.rbegin(), v.rend());
    for (const auto& [a, k] : v) {
        const auto slash = k.find('/');
        const auto it = d.emptyRegions.find(k.substr(slash + 1));
        std::printf("  %-18s %.3f%s\n", k.c_str(), a / d.totalArea,
                    k.rfind("empty", 0) == 0 && it != d.emptyRegions.end() ? (" (" + std::to_string(it->second) + " regions)").c_str() : "");
    }
    std::printf("  all false area     %.3f\n", all / d.totalArea);
    std::printf("# missed wrinkles by family (missed / truth)\n");
    for (const auto& [f, n] : d.truthByFamily) std::printf("  %-12s %d / %d\n", f.c_str(), d.missed.count(f) ? d.missed.at(f) : 0, n);
    std::printf("# missed wrinkles by cause\n");
    for (const auto& [w, n] : d.missedWhy) std::printf("  %-32s %d\n", w.c_str(), n);
    std::printf("# kept-line features (true = most pixels on grown truth boxes): 10/25/50/75/90 %% quantiles\n");
    for (const auto& [k, v0] : d.lineFeature) {
        std::vector<double> v = v0;
        std::sort(v.begin(), v.end());
        auto q = [&](double f) { return v[std::min(v.size() - 1, static_cast<size_t>(f * v.size()))]; };
        std::printf("  %-24s n %4zu: %.2f %.2f %.2f %.2f %.2f\n", k.c_str(), v.size(), q(0.1), q(0.25), q(0.5), q(0.75), q(0.9));
    }
    std::printf("# noise-free contrast of truth wrinkles (median |wrinkled - plain| on the centre line, 8-bit levels)\n");
    for (const auto& [k, v] : d.contrast) {
        int below[4] = {0, 0, 0, 0};
        for (double x : v) for (int t = 0; t < 4; ++t) below[t] += x < t + 1 ? 1 : 0;
        std::printf("  %-7s %3zu wrinkles, median %.1f; contrast < 1: %d, < 2: %d, < 3: %d, < 4: %d\n", k.c_str(), v.size(),
                    median(v), below[0], below[1], below[2], below[3]);
    }
}

}  // namespace

int main(int argc, char** argv) {
    std::string diagnoseDir;
    bool diagnoseOn = false;
    std::vector<std::string> args;
    DetectOptions defaults;
    bool timing = true;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        // Option overrides for sweeps (DetectOptions fields): --smooth --eps-factor --hysteresis --min-length-face
        // --cluster-face --cluster-angle --local-face --local-min --min-contrast --faint-elongation --chain-gap
        // --chain-min --chain-angle; --no-timing skips the dlib timing
        auto num = [&](double& v) {
            if (i + 1 >= argc) throw std::runtime_error(a + " needs a value");
            v = std::atof(argv[++i]);
        };
        if (a == "--smooth") num(defaults.edges.smoothSigma);
        else if (a == "--eps-factor") num(defaults.edges.epsilonSpreadFactor);
        else if (a == "--hysteresis") num(defaults.edges.hysteresis);
        else if (a == "--min-length-face") num(defaults.minLineLengthFace);
        else if (a == "--cluster-face") num(defaults.clusterDistanceFace);
        else if (a == "--cluster-angle") num(defaults.clusterMaxAngleDeg);
        else if (a == "--no-timing") timing = false;
        else if (a == "--local-face") num(defaults.localWindowFace);
        else if (a == "--local-min") num(defaults.edges.localMinShare);
        else if (a == "--min-contrast") num(defaults.minLineContrast);
        else if (a == "--chain-gap") num(defaults.chainGapFace);
        else if (a == "--chain-min") num(defaults.chainMinShare);
        else if (a == "--chain-angle") num(defaults.chainMaxAngleDeg);
        else if (a == "--faint-elongation") num(defaults.faintElongation);
        else if (a == "--diagnose") {
            diagnoseOn = true;
            if (i + 1 < argc && argv[i + 1][0] != '-' && !std::isdigit(static_cast<unsigned char>(argv[i + 1][0]))) diagnoseDir = argv[++i];
        } else {
            args.push_back(a);
        }
    }
    if (!diagnoseDir.empty()) std::filesystem::create_directories(diagnoseDir);
    Diagnosis diag;
    const int cases = !args.empty() ? std::max(1, std::atoi(args[0].c_str())) : 24;
    DetectOptions paper;  // library defaults with the paper's single threshold (no hysteresis)
    paper.edges.hysteresis = 1.0;
    std::printf("# detect_bench: %d face-lab cases (built-in face, 960x720, ~2.8 px/mm)\n", cases);
    const DetectOptions& d = defaults;
    std::printf("defaults: eps = %.2f x 1.4826 MAD(gradients) (floor %.4f), local in tiles of %.2f x face width (>= %.1f x "
                "the global spread; 0 = global), smooth sigma %.1f px, hysteresis %.2f, min line %.2f x face width, "
                "fragments chained over gaps <= %.3f x face width (pieces >= %.1f x min line, within %.0f deg, %.0f px), "
                "faint line: contrast < %.2f and elongation < %.1f, cluster %.2f x face width and %.0f deg, margin %.3f x "
                "face width, neighbourhood %d px\n",
                d.edges.epsilonSpreadFactor, d.edges.epsilonFloor, d.localWindowFace, d.edges.localMinShare, d.edges.smoothSigma,
                d.edges.hysteresis, d.minLineLengthFace, d.chainGapFace, d.chainMinShare, d.chainMaxAngleDeg, d.chainMaxOffset,
                d.minLineContrast, d.faintElongation, d.clusterDistanceFace, d.clusterMaxAngleDeg, d.regionMarginFace,
                d.neighbourhood);
    std::printf("recall: a wrinkle (effective depth >= 0.1 mm) is found when >= 50%% of its visible centre line is inside "
                "auto regions; precision: share of auto-region area on wrinkle boxes grown by 5 px; mask precision: share "
                "of the wrinkle mask within 7 px of furrow pixels\n\n");
    Totals ours, base;
    std::vector<Totals> byExposure(3);
    for (int i = 0; i < cases; ++i) {
        test::FaceLabCaseOptions co;
        co.contrast = diagnoseOn;
        const test::FaceLabCase c = test::makeFaceLabCase(i, co);
        DetectOptions o = defaults, p = paper;
        o.excludeMask = p.excludeMask = c.outsideMesh;
        const DetectResult r = detectWrinkleRegions(c.image, c.landmarks, o);
        const DetectResult rb = detectWrinkleRegions(c.image, c.landmarks, p);
        const DetectionScore sr = scoreDetection(r, c.truth, c.truthMask), sp = scoreDetection(r, test::allWrinkles(c), c.truthMask);
        const DetectionScore br = scoreDetection(rb, c.truth, c.truthMask), bp = scoreDetection(rb, test::allWrinkles(c), c.truthMask);
        ours.add(sr, sp);
        base.add(br, bp);
        byExposure[static_cast<size_t>((i / 3) % 3)].add(sr, sp);
        std::printf("%-48s recall %.3f (%2d/%2d) precision %.3f mask %.3f | paper rule: recall %.3f precision %.3f | eps %.4f\n",
                    c.name.c_str(), sr.recall, sr.found, sr.wrinkles, sp.precision, sp.maskPrecision, br.recall,
                    bp.precision, r.edges.epsilon);
        if (diagnoseOn) diagnose(c, r, diag, diagnoseDir, i);
    }
    if (diagnoseOn) printDiagnosis(diag);
    auto line = [](const char* name, const Totals& t) {
        std::printf("%-28s mean recall %.3f (pooled %d/%d = %.3f), mean precision %.3f, mean mask precision %.3f\n", name,
                    t.recall / t.n, t.found, t.wrinkles, t.wrinkles ? static_cast<double>(t.found) / t.wrinkles : 1.0,
                    t.precision / t.n, t.mask / t.n);
    };
    std::printf("\n");
    line("defaults", ours);
    line("paper rule (hysteresis 1)", base);
    const char* ex[3] = {"exposure -1 stop", "exposure base", "exposure +1 stop"};
    for (int k = 0; k < 3; ++k)
        if (byExposure[static_cast<size_t>(k)].n) line(ex[k], byExposure[static_cast<size_t>(k)]);
    std::printf("ratio defaults / paper rule: recall %.3f, precision %.3f\n\n", (ours.recall / ours.n) / (base.recall / base.n),
                (ours.precision / ours.n) / (base.precision / base.n));

    // The unit test's synthetic faces (tests/detect_fixtures.hpp): 3 exposures x 2 noise levels.
    for (const auto& c : test::scoreSyntheticFaces(defaults))
        std::printf("synthetic face exposure %.1f noise %.0f: %s\n", c.exposure, c.noise, c.score.report().c_str());
    std::printf("\n");
    if (!timing) return 0;
    // Timing: landmarks (dlib HOG + shape predictor) vs the rest of detection.
    cv::Mat photo;
    const std::string data = test::dataDir();
    if (!data.empty() && std::filesystem::exists(data + "/photos/biden.jpg")) photo = readColorImage(data + "/photos/biden.jpg");
    const char* source = photo.empty() ? "face-lab render" : "biden.jpg crop";
    if (photo.empty()) photo = test::makeFaceLabCase(4).image;
#if WRINKLE_HAVE_DLIB
    const auto tl = Clock::now();
    DlibLandmarkDetector detector;
    std::printf("timing (%s, median of 5): dlib model load %.2f s (once per detector, total %.2f s)\n", source,
                detector.loadSeconds(), seconds(tl));
    for (const cv::Size size : {cv::Size(640, 480), cv::Size(1920, 1080)}) {
        // Crop the photo's centre to the target aspect ratio, then resize.
        const double aspect = static_cast<double>(size.width) / size.height;
        cv::Rect crop(0, 0, photo.cols, static_cast<int>(photo.cols / aspect));
        if (crop.height > photo.rows) crop = cv::Rect(0, 0, static_cast<int>(photo.rows * aspect), photo.rows);
        // Centred on the face when dlib finds one in the full image.
        const FaceLandmarks full = detector.detect(photo);
        const cv::Point2f centre = full.found() ? (full.faceBox.tl() + full.faceBox.br()) * 0.5f
                                                : cv::Point2f(photo.cols * 0.5f, photo.rows * 0.5f);
        crop.x = std::clamp(static_cast<int>(centre.x) - crop.width / 2, 0, photo.cols - crop.width);
        crop.y = std::clamp(static_cast<int>(centre.y) - crop.height / 2, 0, photo.rows - crop.height);
        cv::Mat img;
        cv::resize(photo(crop), img, size, 0, 0, cv::INTER_AREA);
        std::vector<double> tlm, trest;
        DetectResult r;
        for (int k = 0; k < 5; ++k) {
            const FaceLandmarks lm = detector.detect(img);
            tlm.push_back(lm.seconds);
            const auto t0 = Clock::now();
            r = detectWrinkleRegions(img, lm, defaults);
            trest.push_back(seconds(t0));
        }
        std::printf("  %4dx%-4d landmarks %.3f s, rest %.3f s, total %.3f s (rest / landmarks %.2f); %s\n", size.width,
                    size.height, median(tlm), median(trest), median(tlm) + median(trest), median(trest) / median(tlm),
                    r.report().c_str());
    }
#else
    std::printf("timing: built without dlib, landmark timing skipped\n");
#endif
    return 0;
}
