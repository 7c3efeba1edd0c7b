// Synthesis on data the project did not render (issue 18): an independent set of
// skin photos and height-gradient inputs (tests/bench/indep_skin.hpp, nothing shared
// with the face lab), each a 512^2 input at 0.25 mm/px with one 256^2 exemplar,
// written as files and run through the command line as a user would
// (`wrinkle-synth synth ... --threads 2`, whole process timed), scored by the
// correlation of the output height with the hidden truth. With EBSYNTH=PATH (or
// --ebsynth PATH) the same cases also go through Ebsynth's CPU build (style = the
// exemplar height, guide = the gradients, 8-bit with one fixed range) in the same run.
// Beside it, the face lab's rows through the same CLI path (family facelab: synth_bench's
// four quality cases, photos under the exemplar texture's light and 60 deg from it, and
// their height gradients, against its 6-exemplar texture set), so that a default chosen
// for the independent photos shows what it does to the face lab's (issue 18).
//
// Usage: synth_indep_bench [--seed N] [--cases N] [--threads N] [--dir DIR]
//          [--tool PATH_TO_wrinkle-synth] [--ebsynth PATH] [--families photo,height,facelab]
//          [--route NAME=FLAGS ...] [--undeclared] [--verbose]
//   --route   extra routes (wrinkle-synth synth flags), e.g. --route "1level=--levels 1";
//             without any, the rows are the CLI defaults and the plain texture route. In FLAGS,
//             {LIGHT} stands for the photo's true light AZIMUTH,ELEVATION,AMBIENT (photo cases).
//   --undeclared  write the inputs and sets without their gradient kinds (EXR attribute,
//             manifest field), as before issue 18; the routes must then pass --input-kind.
#include <sys/resource.h>
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "bench/indep_skin.hpp"
#include "bench/synth_skin_cases.hpp"
#include "wrinkle/io/image_io.hpp"
#include "wrinkle/io/json_io.hpp"
#include "wrinkle/synth/gradient.hpp"
#include "wrinkle/synth/gradient_kind.hpp"

namespace fs = std::filesystem;
using namespace wrinkle;

namespace {

struct Case {
    std::string family, dir, input;  // input file
    std::string set;                 // exemplar set folder
    bool facelab = false;            // scored as synth_bench scores (skin::score, no border)
    std::string light;               // photos: the true light as AZIMUTH,ELEVATION,AMBIENT
    cv::Mat truth;
};

struct Route {
    std::string name, flags;
};

double childCpuSeconds() {
    rusage u{};
    getrusage(RUSAGE_CHILDREN, &u);
    return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

// Runs cmd through the shell: wall seconds, and the CPU seconds of the process (user + system).
double runTimed(const std::string& cmd, int& status, double& cpu) {
    const double c0 = childCpuSeconds();
    const auto t0 = std::chrono::steady_clock::now();
    const int rc = std::system(cmd.c_str());
    status = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
    cpu = childCpuSeconds() - c0;
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::string loadAverage() {
    std::ifstream f("/proc/loadavg");
    std::string s;
    f >> s;
    return s.empty() ? "?" : s;
}

std::string quote(const std::string& s) { return "'" + s + "'"; }

double spreadOf(const cv::Mat& gx, const cv::Mat& gy) {
    std::vector<float> v;
    for (const cv::Mat* m : {&gx, &gy})
        for (int y = 0; y < m->rows; ++y)
            for (int x = 0; x < m->cols; ++x) v.push_back(std::fabs(m->at<float>(y, x)));
    std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(v.size() / 2), v.end());
    return 1.4826 * v[v.size() / 2];  // |g| median (gradients are centred near 0)
}

// 8-bit guide PNG: R = gx, G = gy mapped from [-range, range] (B = 0).
void writeGuide(const std::string& path, const cv::Mat& gx, const cv::Mat& gy, double range, double scale) {
    cv::Mat out(gx.size(), CV_8UC3);
    for (int y = 0; y < gx.rows; ++y)
        for (int x = 0; x < gx.cols; ++x) {
            auto q = [&](float v) { return cv::saturate_cast<uchar>(127.5 + 127.5 * scale * v / range); };
            out.at<cv::Vec3b>(y, x) = cv::Vec3b(0, q(gy.at<float>(y, x)), q(gx.at<float>(y, x)));  // BGR
        }
    writeImage(path, out);
}

struct Stat {
    std::vector<double> corr, wall, cpu;
    int failures = 0;
    double mean(const std::vector<double>& v) const {
        double s = 0;
        for (double x : v) s += x;
        return v.empty() ? 0 : s / double(v.size());
    }
};

}  // namespace

int main(int argc, char** argv) {
    std::setvbuf(stdout, nullptr, _IOLBF, 0);
    unsigned seed = 1;
    int cases = 8, threads = 2;
    bool verbose = false, undeclared = false;
    std::string dir = (fs::temp_directory_path() / "wrinkle_synth_indep").string();
    std::string tool = std::string(WRINKLE_TOOLS_DIR) + "/wrinkle-synth";
    std::string ebsynth = std::getenv("EBSYNTH") ? std::getenv("EBSYNTH") : "";
    std::string families = "photo,height,facelab";
    std::vector<Route> routes;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        auto next = [&]() -> std::string { return i + 1 < argc ? argv[++i] : ""; };
        if (a == "--seed") seed = unsigned(std::stoul(next()));
        else if (a == "--cases") cases = std::stoi(next());
        else if (a == "--threads") threads = std::stoi(next());
        else if (a == "--dir") dir = next();
        else if (a == "--tool") tool = next();
        else if (a == "--ebsynth") ebsynth = next();
        else if (a == "--families") families = next();
        else if (a == "--verbose") verbose = true;
        else if (a == "--undeclared") undeclared = true;
        else if (a == "--route") {
            const std::string r = next();
            const size_t eq = r.find('=');
            routes.push_back({r.substr(0, eq), eq == std::string::npos ? "" : r.substr(eq + 1)});
        } else {
            std::fprintf(stderr, "synth_indep_bench: unknown argument %s\n", a.c_str());
            return 2;
        }
    }
    if (!fs::exists(tool)) {
        std::fprintf(stderr, "synth_indep_bench: %s not found (build wrinkle-synth)\n", tool.c_str());
        return 2;
    }
    // without --route: the CLI defaults beside the plain texture route with the settings that
    // were the defaults before issue 18 (2 levels, 1 EM iteration, k-NN tables, no operator fit)
    if (routes.empty())
        routes = {{"defaults", ""},
                  {"plain texture (old settings)",
                   "--gradients texture --no-fit-operator --levels 2 --em-iterations 1 --knn 8 --pm-first 4"}};
    const double mm = 0.25;
    const int n = 512, en = 256;
    std::printf("synth_indep_bench: independent set (tests/bench/indep_skin.hpp), seed %u, %d photo + %d height-gradient "
                "cases, %dx%d at %.2f mm/px vs one %dx%d exemplar; face lab (synth_skin_cases.hpp): 4 cases x (same light, "
                "60 deg, height gradient) vs 6 exemplars of 256x256; %d threads, whole process per case\n",
                seed, cases, cases, n, n, mm, en, en, threads);

    // --- the cases ---------------------------------------------------------------
    std::vector<Case> all;
    std::map<std::string, double> gradRange;  // per case dir: Ebsynth's fixed guide range
    for (const std::string fam : {"photo", "height"}) {
        if (families.find(fam) == std::string::npos) continue;
        for (int k = 0; k < cases; ++k) {
            std::mt19937_64 g(uint64_t(seed) * 1000003ull + (fam == "photo" ? 0 : 500) + uint64_t(k));
            Case c;
            c.family = fam;
            c.dir = dir + "/" + fam + "_" + std::to_string(k);
            c.set = c.dir + "/set";
            fs::create_directories(c.set);
            const indep::Style si = indep::drawStyle(g), se = indep::drawStyle(g);
            c.truth = indep::makeHeight(n, mm, si, g);
            const cv::Mat eh = indep::makeHeight(en, mm, se, g);
            ExrImage ex;
            cv::Mat egx, egy;
            ExrImage in;
            if (fam == "photo") {
                indep::Shot si_, se_;
                si_.azimuthDeg = indep::uni(g, -160, -20);
                si_.elevationDeg = indep::uni(g, 30, 60);
                se_.azimuthDeg = si_.azimuthDeg + indep::uni(g, -20, 20);  // same rig, not the same light
                se_.elevationDeg = indep::uni(g, 30, 60);
                for (indep::Shot* s : {&si_, &se_}) {
                    s->exposure = indep::uni(g, 0.6, 1.3);
                    s->ambient = indep::uni(g, 0.15, 0.35);
                    s->specular = indep::uni(g, 0.04, 0.2);
                    s->shininess = indep::uni(g, 15, 60);
                    s->cavity = indep::uni(g, 0.3, 0.7);
                    s->blotch = indep::uni(g, 0.05, 0.2);
                    s->tone = cv::Vec3d(indep::uni(g, 0.3, 0.6), indep::uni(g, 0.4, 0.7), indep::uni(g, 0.6, 0.9));
                }
                c.light = std::to_string(si_.azimuthDeg) + "," + std::to_string(si_.elevationDeg) + "," +
                          std::to_string(si_.ambient);
                const cv::Mat photo = indep::renderPhoto(c.truth, mm, si_, g);
                const cv::Mat ephoto = indep::renderPhoto(eh, mm, se_, g);
                c.input = c.dir + "/input.png";
                writeImage(c.input, photo);
                writeImage(c.dir + "/set/photo.png", ephoto);
                std::vector<cv::Mat> eg(2);
                cv::split(gradientFromImage(ephoto), eg);
                egx = eg[0];
                egy = eg[1];
            } else {
                indep::centralDifferences(eh, egx, egy);
                cv::Mat gx, gy;
                indep::centralDifferences(c.truth, gx, gy);
                in.add("gx", gx);
                in.add("gy", gy);
                if (!undeclared) in.attributes[kGradientKindAttribute] = toString(GradientKind::HeightCentral);
                c.input = c.dir + "/input.exr";
                writeExr(c.input, in);
            }
            ex.add("gx", egx);
            ex.add("gy", egy);
            ex.add("h", eh);
            writeExr(c.dir + "/set/00_exemplar.exr", ex);
            const char* kind = fam == "photo" ? "luminance" : "height-central";
            nlohmann::json man = {{"format", "wrinkle-exemplar-set"}, {"version", 1},
                                  {"exemplars", {{{"name", "exemplar"}, {"file", "00_exemplar.exr"}, {"mmPerPixel", mm},
                                                  {"width", en}, {"height", en}}}}};
            if (!undeclared) man["gradientKind"] = kind;
            writeJson(c.dir + "/set/manifest.json", man);
            ExrImage t;
            t.add("h", c.truth);
            writeExr(c.dir + "/truth.exr", t);
            // Ebsynth's inputs: style = exemplar height (8-bit over its range), guides = the
            // gradients (8-bit over one fixed range, +-4 x the exemplar's robust spread; the
            // input's gradients scaled to the exemplar's spread first, as wrinkle-synth does)
            double lo, hi;
            cv::minMaxLoc(eh, &lo, &hi);
            cv::Mat style;
            eh.convertTo(style, CV_8U, 255.0 / (hi - lo), -255.0 * lo / (hi - lo));
            cv::Mat style3;
            cv::cvtColor(style, style3, cv::COLOR_GRAY2BGR);
            writeImage(c.dir + "/eb_style.png", style3);
            std::ofstream(c.dir + "/eb_range.txt") << lo << " " << hi << "\n";
            const double es = spreadOf(egx, egy);
            std::vector<cv::Mat> ig(2);
            if (fam == "photo") cv::split(gradientFromImage(readColorImage(c.input)), ig);
            else { ig[0] = in.channel("gx"); ig[1] = in.channel("gy"); }
            const double is = spreadOf(ig[0], ig[1]);
            writeGuide(c.dir + "/eb_source.png", egx, egy, 4 * es, 1.0);
            writeGuide(c.dir + "/eb_target.png", ig[0], ig[1], 4 * es, fam == "photo" ? es / std::max(is, 1e-12) : 1.0);
            all.push_back(c);
        }
    }

    // --- the face lab's cases (synth_bench's quality cases and its 6-exemplar texture set,
    // tests/bench/synth_skin_cases.hpp), written as files and run through the same CLI path:
    // same light as the exemplar texture, 60 deg apart, and the height gradient (Sobel)
    if (families.find("facelab") != std::string::npos) {
        skin::Light texLight;
        texLight.azimuthDeg = -120;
        const std::string setDir = dir + "/facelab_set";
        ExemplarSet texSet = skin::makeExemplarSet(256, mm, 7, texLight, 6);
        texSet.gradientKind = GradientKind::Luminance;
        texSet.save(setDir);
        struct FaceCase { const char* name; double orient, jitter; unsigned seed; cv::Vec3d tone; double exposure; };
        const FaceCase fc[] = {{"forehead", 0, 15, 101, {0.55, 0.66, 0.86}, 1.0},
                               {"mixed", 0, 90, 102, {0.35, 0.48, 0.70}, 0.8},
                               {"oblique", 45, 20, 103, {0.60, 0.70, 0.90}, 1.1},
                               {"forehead2", 10, 20, 104, {0.45, 0.55, 0.75}, 0.7}};
        for (const FaceCase& f : fc) {
            skin::CaseOptions o;
            o.size = 512;
            o.furrows = 24;
            o.orientationDeg = f.orient;
            o.jitterDeg = f.jitter;
            o.seed = f.seed;
            const cv::Mat truth = skin::makeHeight(o);
            for (const std::string fam : {"facelab-same", "facelab-60", "facelab-height"}) {
                Case c;
                c.family = fam;
                c.facelab = true;
                c.set = setDir;
                c.truth = truth;
                c.dir = dir + "/" + fam + "_" + f.name;
                fs::create_directories(c.dir);
                if (fam == "facelab-height") {
                    const cv::Mat g = gradientFromHeight(truth);
                    std::vector<cv::Mat> p;
                    cv::split(g, p);
                    ExrImage in;
                    in.add("gx", p[0]);
                    in.add("gy", p[1]);
                    if (!undeclared) in.attributes[kGradientKindAttribute] = toString(GradientKind::HeightSobel);
                    c.input = c.dir + "/input.exr";
                    writeExr(c.input, in);
                } else {
                    skin::Light l = texLight;
                    if (fam == "facelab-60") l.azimuthDeg += 60;
                    c.light = std::to_string(l.azimuthDeg) + "," + std::to_string(l.elevationDeg) + "," +
                              std::to_string(l.ambient);
                    c.input = c.dir + "/input.png";
                    writeImage(c.input, skin::shade(truth, mm, l, f.tone, f.exposure));
                }
                all.push_back(c);
            }
        }
    }

    // --- the runs ----------------------------------------------------------------
    struct Row { std::string name; bool ebsynth; std::string flags; };
    std::vector<Row> rows;
    for (const Route& r : routes) rows.push_back({r.name, false, r.flags});
    const bool haveEb = !ebsynth.empty() && fs::exists(ebsynth);
    if (haveEb) {
        rows.push_back({"ebsynth fast", true, "-searchvoteiters 2 -patchmatchiters 2"});
        rows.push_back({"ebsynth default", true, ""});
    }
    std::map<std::string, std::map<std::string, Stat>> stats;  // family -> row -> stat
    for (const Case& c : all) {
        for (size_t ri = 0; ri < rows.size(); ++ri) {
            const Row& row = rows[ri];
            const std::string out = c.dir + "/out_" + std::to_string(ri) + (row.ebsynth ? ".png" : ".exr");
            fs::remove(out);
            // every run cold: no k-NN tables cached beside the set by an earlier run or row
            if (row.ebsynth && c.facelab) continue;  // a 6-exemplar set: Ebsynth takes one style image
            for (const auto& e : fs::directory_iterator(c.set))
                if (e.path().filename().string().rfind("cache_", 0) == 0) fs::remove(e.path());
            std::string cmd, flags = row.flags;
            if (flags.find("{LIGHT}") != std::string::npos && c.light.empty()) continue;  // no light: a height case
            for (size_t at; (at = flags.find("{LIGHT}")) != std::string::npos;) flags.replace(at, 7, c.light);
            if (!row.ebsynth)
                cmd = quote(tool) + " synth --input " + quote(c.input) + " --exemplars " + quote(c.set) + " -o " +
                      quote(out) + " --threads " + std::to_string(threads) + " " + flags;
            else
                cmd = "OMP_NUM_THREADS=" + std::to_string(threads) + " " + quote(ebsynth) + " -style " +
                      quote(c.dir + "/eb_style.png") + " -guide " + quote(c.dir + "/eb_source.png") + " " +
                      quote(c.dir + "/eb_target.png") + " -backend cpu -output " + quote(out) + " " + flags;
            cmd += " > " + quote(c.dir + "/log_" + std::to_string(ri) + ".txt") + " 2>&1";
            int status = 0;
            double cpu = 0;
            const double wall = runTimed(cmd, status, cpu);
            Stat& s = stats[c.family][row.name];
            if (status != 0 || !fs::exists(out)) {
                ++s.failures;
                std::printf("  %s %s: FAILED (exit %d, log %s/log_%zu.txt)\n", c.dir.c_str(), row.name.c_str(), status,
                            c.dir.c_str(), ri);
                continue;
            }
            cv::Mat h;
            if (!row.ebsynth) h = readExr(out, {"h"}).channel("h");
            else {
                double lo = 0, hi = 1;
                std::ifstream(c.dir + "/eb_range.txt") >> lo >> hi;
                cv::Mat g8 = readGrayImage(out);
                g8.convertTo(h, CV_32F, (hi - lo) / 255.0, lo);
            }
            const double corr = c.facelab ? skin::score(h, c.truth).correlation : indep::correlation(h, c.truth);
            s.corr.push_back(corr);
            s.wall.push_back(wall);
            s.cpu.push_back(cpu);
            if (verbose)
                std::printf("  %-12s %-28s corr %.3f  %.2f s (CPU %.2f s)\n", fs::path(c.dir).filename().c_str(),
                            row.name.c_str(), corr, wall, cpu);
        }
    }

    // --- the table: the face lab's rows first, then the independent set's --------------
    const std::vector<std::pair<std::string, std::string>> order = {
        {"facelab-same", "face lab, same light as the exemplar texture (synth_bench's cases, 6-exemplar set)"},
        {"facelab-60", "face lab, photo light 60 deg from the exemplar texture's"},
        {"facelab-height", "face lab, height gradients (Sobel)"},
        {"photo", "independent set, photos"},
        {"height", "independent set, height gradients (central differences)"}};
    for (const auto& [fam, title] : order) {
        const auto fit = stats.find(fam);
        if (fit == stats.end()) continue;
        const auto& byRow = fit->second;
        const bool face = fam.rfind("facelab", 0) == 0;
        const std::string label = face ? fam : "indep-" + fam;
        size_t n = 0;
        for (const auto& [name, s] : byRow) n = std::max(n, s.corr.size() + size_t(s.failures));
        std::printf("%s (mean of %zu cases):\n", title.c_str(), n);
        for (const Row& row : rows) {
            const auto it = byRow.find(row.name);
            if (it == byRow.end()) continue;
            const Stat& s = it->second;
            const auto [mn, mx] = s.corr.empty() ? std::pair<double, double>{0, 0}
                                                 : std::pair<double, double>{*std::min_element(s.corr.begin(), s.corr.end()),
                                                                             *std::max_element(s.corr.begin(), s.corr.end())};
            std::printf("  %-14s %-34s corr %.3f (%.2f..%.2f)  wall %.2f s/case, CPU %.2f s%s\n", label.c_str(),
                        row.name.c_str(), s.mean(s.corr), mn, mx, s.mean(s.wall), s.mean(s.cpu),
                        s.failures ? (" (" + std::to_string(s.failures) + " failed)").c_str() : "");
        }
        if (face) continue;  // Ebsynth takes one style image; the face lab's set has six
        if (!haveEb) {
            std::printf("  %-14s ebsynth side by side: skipped (set EBSYNTH=PATH to its CPU build)\n", label.c_str());
            continue;
        }
        const Stat& ours = byRow.at(rows.front().name);
        const Stat& fast = byRow.at("ebsynth fast");
        const Stat& def = byRow.at("ebsynth default");
        std::printf("  %-14s %s vs ebsynth: corr %+.3f vs default (target >= +0.05 on photos), %+.3f vs fast; "
                    "wall x%.2f of fast's (target <= 0.5), x%.2f of default's; CPU x%.2f of fast's\n",
                    label.c_str(), rows.front().name.c_str(), ours.mean(ours.corr) - def.mean(def.corr),
                    ours.mean(ours.corr) - fast.mean(fast.corr), ours.mean(ours.wall) / fast.mean(fast.wall),
                    ours.mean(ours.wall) / def.mean(def.wall), ours.mean(ours.cpu) / fast.mean(fast.cpu));
    }
    std::printf("load average at the end %s (wall times on a busy machine are not speed figures; CPU times hold)\n",
                loadAverage().c_str());
    return 0;
}
