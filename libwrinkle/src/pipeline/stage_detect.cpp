// Stage: salient wrinkle regions and lines (paper 3.2), with the mesh's outline excluded.
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "pipeline/detail_stages.hpp"
#include "wrinkle/detect/edge_points.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/synth/line_directions.hpp"

namespace wrinkle::detail {

void detectStage(const PipelineContext& c, const FaceLandmarks& lm, const cv::Mat& shading, WrinkleSynthResult& res) {
    const WrinkleSynthInput& in = c.in;
    const WrinkleSynthOptions& opt = c.opt;
    const ProgressCallback& progress = c.progress;
    const std::string& what = c.what;
    const cv::Mat& image = c.image;
    const cv::Size size = c.size;
    const bool camera = c.camera;
    const RenderResult& view = c.view;
    auto t = PipelineClock::now();
    DetectOptions dopt = opt.detect;
    dopt.neighbourhood = opt.displace.neighbourhoodPx;
    if (camera && opt.outlineMarginPx > 0) {
        // the face's silhouette against the background and the mesh border are strong edges, not wrinkles
        const int k = 2 * opt.outlineMarginPx + 1;
        cv::Mat inner, outline;
        cv::erode(view.mask, inner, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(k, k)), cv::Point(-1, -1), 1,
                  cv::BORDER_CONSTANT, cv::Scalar(0));
        outline = inner == 0;
        if (!dopt.excludeMask.empty() && dopt.excludeMask.size() == size) outline |= (dopt.excludeMask != 0);
        dopt.excludeMask = outline;
    }
    if (!shading.empty()) dopt.shading = shading;
    dopt.minLineCoherence = opt.minLineCoherence;
    // the photo smoothed along its local line direction over the mesh's footprint (detectAlongMm): a
    // furrow that pores, noise or stubble broke into short troughs becomes one line again
    cv::Mat detectImage = image;
    if (camera && opt.detectAlongMm > 0 && cv::countNonZero(view.mask) > 0) {
        std::vector<float> depths;
        for (int y = 0; y < size.height; y += 2)
            for (int x = 0; x < size.width; x += 2)
                if (view.mask.at<uchar>(y, x) && view.depth.at<float>(y, x) > 0) depths.push_back(view.depth.at<float>(y, x));
        if (!depths.empty()) {
            std::nth_element(depths.begin(), depths.begin() + depths.size() / 2, depths.end());
            const auto& k = in.mapping.camera.intrinsics;
            const double mmPerPx = 1000.0 * depths[depths.size() / 2] / std::sqrt(k.fx * k.fy);
            const double along = opt.detectAlongMm / mmPerPx;
            if (along >= 0.3) {
                const int grow = int(std::ceil(3.0 * along)) + 4;
                const cv::Rect b = cv::boundingRect(view.mask);
                const cv::Rect r = cv::Rect(b.x - grow, b.y - grow, b.width + 2 * grow, b.height + 2 * grow) & cv::Rect(0, 0, size.width, size.height);
                detectImage = image.clone();
                const cv::Mat part = detectImage(r);
                smoothAlongLines(part, lineDirections(luminance(part), 0.5 * along, along), along).copyTo(part);
            }
        }
    }
    res.detect = detectWrinkleRegions(detectImage, lm, dopt, progress ? ProgressCallback([&](const std::string& stage, double f) {
        reportProgress(progress, stage, 0.1 + 0.1 * f);
    }) : ProgressCallback{});
    res.lineMask = cv::Mat::zeros(size, CV_8U);
    for (const auto& l : res.detect.keptLines)
        for (const auto& p : l.points)
            if (p.x >= 0 && p.y >= 0 && p.x < size.width && p.y < size.height) res.lineMask.at<uchar>(p) = 255;
    if (dopt.fillUserBoxes)
        for (const auto& g : res.detect.regions)
            if (g.source == "user") res.lineMask(g.box & cv::Rect(0, 0, size.width, size.height)).setTo(255);
    if (!in.wrinkleMask.empty()) {
        // a given mask replaces the detected lines; its pixels outside every region form one more region
        if (in.wrinkleMask.size() != size || in.wrinkleMask.type() != CV_8UC1)
            throw InvalidInputError(what + ": wrinkle mask is " + std::to_string(in.wrinkleMask.cols) + "x" +
                                    std::to_string(in.wrinkleMask.rows) + ", need CV_8U of the image's size");
        res.lineMask = in.wrinkleMask != 0;
        const int k = 2 * dopt.neighbourhood + 1;
        cv::dilate(res.lineMask, res.detect.wrinkleMask, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(k, k)));
        cv::Mat rest = res.lineMask.clone();
        for (const auto& g : res.detect.regions) rest(g.box & cv::Rect(0, 0, size.width, size.height)).setTo(0);
        if (cv::countNonZero(rest) > 0) {
            DetectedRegion g;
            g.box = cv::boundingRect(rest);
            g.source = "mask";
            res.detect.regions.push_back(g);
        }
    }
    res.secondsDetect = secondsSince(t);
}

}  // namespace wrinkle::detail
