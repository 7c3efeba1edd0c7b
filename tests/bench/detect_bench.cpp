// Detection benchmark (issue 5): recall / precision on face-lab renders with known
// wrinkles (identity, expression, light, exposure +-1 stop, noise), against the
// paper's single-threshold rule as the in-run baseline; and timing on 640x480 and
// 1920x1080 images split into landmarks (dlib) and the rest of the detection.
// Run: build/tests/bench/detect_bench [cases=24]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "detect_facelab_cases.hpp"
#include "test_support.hpp"
#include "wrinkle/config.hpp"
#include "wrinkle/detect/detection_score.hpp"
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

}  // namespace

int main(int argc, char** argv) {
    const int cases = argc > 1 ? std::max(1, std::atoi(argv[1])) : 24;
    const DetectOptions defaults;
    DetectOptions paper = defaults;  // the paper's single threshold (no hysteresis)
    paper.edges.hysteresis = 1.0;
    std::printf("# detect_bench: %d face-lab cases (built-in face, 960x720, ~2.8 px/mm)\n", cases);
    std::printf("defaults: eps = %.1f x 1.4826 MAD(gradients) (floor %.4f), smooth sigma %.1f px, hysteresis %.2f, "
                "min line %.2f x face width, cluster %.2f x face width, margin %.3f x face width, neighbourhood %d px\n",
                defaults.edges.epsilonSpreadFactor, defaults.edges.epsilonFloor, defaults.edges.smoothSigma,
                defaults.edges.hysteresis, defaults.minLineLengthFace, defaults.clusterDistanceFace, defaults.regionMarginFace,
                defaults.neighbourhood);
    std::printf("recall: a wrinkle (effective depth >= 0.1 mm) is found when >= 50%% of its visible centre line is inside "
                "auto regions; precision: share of auto-region area on wrinkle boxes grown by 5 px; mask precision: share "
                "of the wrinkle mask within 7 px of furrow pixels\n\n");
    Totals ours, base;
    std::vector<Totals> byExposure(3);
    for (int i = 0; i < cases; ++i) {
        const test::FaceLabCase c = test::makeFaceLabCase(i);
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
    }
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
