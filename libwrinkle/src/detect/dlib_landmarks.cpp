// dlib backend of the landmark interface: HOG frontal face detector + 68-point
// shape predictor. Compiled only when dlib is found (CMake drops dlib_*.cpp
// otherwise; landmarks.cpp then provides a throwing fallback). dlib's heavy
// headers stay in this file.
#include <dlib/image_processing.h>
#include <dlib/image_processing/frontal_face_detector.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <opencv2/imgproc.hpp>

#include "detail/fs_query.hpp"
#include "wrinkle/config.hpp"
#include "wrinkle/detect/landmarks.hpp"
#include "wrinkle/error.hpp"

namespace wrinkle {

struct DlibLandmarkDetector::Impl {
    DlibLandmarkOptions options;
    dlib::frontal_face_detector detector = dlib::get_frontal_face_detector();
    dlib::shape_predictor predictor;
    double loadSeconds = 0;
};

namespace {

using Clock = std::chrono::steady_clock;

void toDlib(const cv::Mat& grey, dlib::array2d<unsigned char>& out) {
    out.set_size(grey.rows, grey.cols);
    for (int y = 0; y < grey.rows; ++y) {
        const uchar* src = grey.ptr<uchar>(y);
        for (int x = 0; x < grey.cols; ++x) out[y][x] = src[x];
    }
}

cv::Mat toGrey8(const cv::Mat& image) {
    if (image.empty()) throw InvalidInputError("DlibLandmarkDetector: empty image");
    cv::Mat img8;
    if (image.depth() == CV_8U) img8 = image;
    else if (image.depth() == CV_16U) image.convertTo(img8, CV_8U, 1.0 / 257.0);
    else if (image.depth() == CV_32F) image.convertTo(img8, CV_8U, 255.0);
    else throw InvalidInputError("DlibLandmarkDetector: unsupported pixel depth (need 8-bit, 16-bit or float)");
    cv::Mat grey;
    switch (img8.channels()) {
        case 1: grey = img8; break;
        case 3: cv::cvtColor(img8, grey, cv::COLOR_BGR2GRAY); break;
        case 4: cv::cvtColor(img8, grey, cv::COLOR_BGRA2GRAY); break;
        default: throw InvalidInputError("DlibLandmarkDetector: unsupported channel count " + std::to_string(img8.channels()));
    }
    return grey;
}

}  // namespace

DlibLandmarkDetector::DlibLandmarkDetector(const DlibLandmarkOptions& options) {
    const auto t0 = Clock::now();
    const std::string& path = options.modelPath;
    if (path.empty()) throw InvalidInputError("DlibLandmarkDetector: empty landmark model path");
    if (!detail::isRegularFile(path))
        throw IoError(fileMessage(path, "landmark model not found (install Debian package libdlib-data, or pass "
                                        "the path of shape_predictor_68_face_landmarks.dat)"));
    impl_ = std::make_unique<Impl>();
    impl_->options = options;
    std::ifstream in(path, std::ios::binary);
    if (!in) throw IoError(fileMessage(path, "cannot open the landmark model"));
    try {
        dlib::deserialize(impl_->predictor, in);
    } catch (const std::exception& e) {
        throw IoError(fileMessage(path, std::string("not a dlib shape predictor: ") + e.what()));
    }
    if (impl_->predictor.num_parts() != static_cast<unsigned long>(kNumFaceLandmarks))
        throw IoError(fileMessage(path, "shape predictor has " + std::to_string(impl_->predictor.num_parts()) +
                                            " parts, need 68"));
    impl_->loadSeconds = std::chrono::duration<double>(Clock::now() - t0).count();
}

DlibLandmarkDetector::~DlibLandmarkDetector() = default;

double DlibLandmarkDetector::loadSeconds() const { return impl_->loadSeconds; }

FaceLandmarks DlibLandmarkDetector::detect(const cv::Mat& image) {
    const auto t0 = Clock::now();
    const cv::Mat grey = toGrey8(image);
    FaceLandmarks lm;
    lm.source = "dlib";
    auto finish = [&]() {
        lm.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
        return lm;
    };
    const int longSide = std::max(grey.cols, grey.rows);
    if (std::min(grey.cols, grey.rows) < 40) {
        lm.reason = "no face found (image " + std::to_string(grey.cols) + "x" + std::to_string(grey.rows) +
                    " is too small for the face detector)";
        return finish();
    }
    try {
        // Face detection on a scaled copy; small images are tried upsampled too.
        std::vector<double> scales;
        const int maxSide = impl_->options.maxDetectSide;
        scales.push_back(maxSide > 0 && longSide > maxSide ? static_cast<double>(maxSide) / longSide : 1.0);
        if (longSide < 800)
            for (int k = 1; k <= impl_->options.upsampleSmall; ++k) scales.push_back(std::pow(2.0, k));
        std::vector<dlib::rectangle> faces;
        double used = 1.0;
        for (double s : scales) {
            cv::Mat scaled;
            if (s == 1.0) scaled = grey;
            else cv::resize(grey, scaled, cv::Size(), s, s, s < 1.0 ? cv::INTER_AREA : cv::INTER_LINEAR);
            dlib::array2d<unsigned char> img;
            toDlib(scaled, img);
            faces = impl_->detector(img);
            used = s;
            if (!faces.empty()) break;
        }
        lm.facesFound = static_cast<int>(faces.size());
        if (faces.empty()) {
            lm.reason = "no face found by dlib's HOG detector";
            return finish();
        }
        std::stable_sort(faces.begin(), faces.end(),
                         [](const dlib::rectangle& a, const dlib::rectangle& b) { return a.area() > b.area(); });
        for (const auto& f : faces)
            lm.faceBoxes.emplace_back(float(f.left() / used), float(f.top() / used), float(f.width() / used),
                                      float(f.height() / used));
        const int want = impl_->options.faceIndex;
        if (want < 0 || want >= int(faces.size())) {
            lm.reason = "face " + std::to_string(want) + " asked for, but dlib found " + std::to_string(faces.size()) +
                        " face(s) (0 = the largest)";
            return finish();
        }
        lm.faceIndex = want;
        const auto& best = faces[size_t(want)];
        const dlib::rectangle box(std::lround(best.left() / used), std::lround(best.top() / used),
                                  std::lround(best.right() / used), std::lround(best.bottom() / used));
        lm.faceBox = cv::Rect2f(static_cast<float>(box.left()), static_cast<float>(box.top()), static_cast<float>(box.width()),
                                static_cast<float>(box.height()));
        dlib::array2d<unsigned char> full;
        toDlib(grey, full);
        const dlib::full_object_detection shape = impl_->predictor(full, box);
        for (unsigned long i = 0; i < shape.num_parts(); ++i)
            lm.points.emplace_back(static_cast<float>(shape.part(i).x()), static_cast<float>(shape.part(i).y()));
    } catch (const Error&) {
        throw;
    } catch (const std::exception& e) {
        throw Error(std::string("DlibLandmarkDetector: dlib failed: ") + e.what());
    }
    return finish();
}

FaceLandmarks DlibLandmarkDetector::detectInBox(const cv::Mat& image, const cv::Rect2f& faceBox) {
    const auto t0 = Clock::now();
    if (image.empty()) throw InvalidInputError("DlibLandmarkDetector: empty image");
    FaceLandmarks lm;
    lm.source = "dlib";
    lm.faceBox = faceBox;
    auto finish = [&]() {
        lm.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
        return lm;
    };
    // The predictor reads pixels near the box only: convert the box grown by half its size on each side.
    const cv::Rect full(0, 0, image.cols, image.rows);
    const float mx = 0.5f * faceBox.width, my = 0.5f * faceBox.height;
    const cv::Rect crop = cv::Rect(cv::Rect2f(faceBox.x - mx, faceBox.y - my, faceBox.width + 2 * mx, faceBox.height + 2 * my)) & full;
    if (!(faceBox.width >= 16 && faceBox.height >= 16) || crop.width < 16 || crop.height < 16) {
        lm.reason = "face box outside the image or too small";
        return finish();
    }
    try {
        const cv::Mat grey = toGrey8(image(crop));
        dlib::array2d<unsigned char> img;
        toDlib(grey, img);
        // dlib boxes are inclusive: width = right - left + 1 (FaceLandmarks::faceBox holds that width).
        const long left = std::lround(faceBox.x - crop.x), top = std::lround(faceBox.y - crop.y);
        const dlib::rectangle box(left, top, left + std::lround(faceBox.width) - 1, top + std::lround(faceBox.height) - 1);
        const dlib::full_object_detection shape = impl_->predictor(img, box);
        for (unsigned long i = 0; i < shape.num_parts(); ++i)
            lm.points.emplace_back(static_cast<float>(shape.part(i).x() + crop.x), static_cast<float>(shape.part(i).y() + crop.y));
        lm.facesFound = 1;
    } catch (const Error&) {
        throw;
    } catch (const std::exception& e) {
        throw Error(std::string("DlibLandmarkDetector: dlib failed: ") + e.what());
    }
    return finish();
}

}  // namespace wrinkle
