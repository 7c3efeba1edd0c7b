// Stage: the synthesized height's scale from the photo's shading, per detected region.
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "pipeline/detail_stages.hpp"

namespace wrinkle::detail {

void depthScaleStage(const PipelineContext& c, const cv::Mat& hood, const PhotoLight& light, WrinkleSynthResult& res) {
    // camera mapping with a light from the photo or given: UV photos have no mesh view to shade
    if (!c.camera || light.mode == LightMode::Exemplar || res.mmPerPixel <= 0 || c.view.depth.empty()) return;
    const auto t = PipelineClock::now();
    const cv::Rect whole(0, 0, c.size.width, c.size.height);
    const int grow = c.opt.displace.neighbourhoodPx + 2;
    cv::Mat done = cv::Mat::zeros(c.size, CV_8U);
    std::vector<cv::Mat> masks;
    std::vector<cv::Rect> rois;
    for (const auto& g : res.detect.regions) {
        const cv::Rect box = cv::Rect(g.box.x - grow, g.box.y - grow, g.box.width + 2 * grow, g.box.height + 2 * grow) & whole;
        if (box.empty()) continue;
        cv::Mat mask = cv::Mat::zeros(c.size, CV_8U);
        mask(box) = hood(box) & ~done(box);
        if (cv::countNonZero(mask) == 0) continue;
        // the region with room for the filters (3 sigma of the high-pass), intrinsics moved with it
        const int pad = int(std::ceil(3.0 * c.opt.shadingScale.highPassMm / res.mmPerPixel)) + 2;
        const cv::Rect roi = cv::Rect(box.x - pad, box.y - pad, box.width + 2 * pad, box.height + 2 * pad) & whole;
        Intrinsics k = c.in.mapping.camera.intrinsics;
        k.cx -= roi.x;
        k.cy -= roi.y;
        k.width = roi.width;
        k.height = roi.height;
        const ShadingScale s = heightScaleFromShading(light.depthPhoto(roi), res.heightMm(roi), mask(roi), c.view.depth(roi),
                                                      c.view.normals(roi), k, light.cameraLight, res.mmPerPixel,
                                                      c.opt.shadingScale);
        done |= mask;
        res.heightScales.push_back({box, s});
        masks.push_back(mask);
        rois.push_back(roi);
    }
    // regions without an estimate: the median of the estimated scales (shareScale)
    std::vector<double> estimated;
    for (const auto& h : res.heightScales)
        if (h.scale.estimated) estimated.push_back(h.scale.scale);
    if (c.opt.shadingScale.shareScale && !estimated.empty()) {
        std::nth_element(estimated.begin(), estimated.begin() + estimated.size() / 2, estimated.end());
        for (auto& h : res.heightScales)
            if (!h.scale.estimated) {
                h.scale.scale = estimated[estimated.size() / 2];
                h.scale.shared = true;
            }
    }
    // applied after every estimate, so each region is measured on the synthesized height
    const cv::Mat before = res.heightMm.clone();
    for (size_t i = 0; i < masks.size(); ++i)
        if (res.heightScales[i].scale.estimated || res.heightScales[i].scale.shared) {
            const cv::Mat scaled = before * res.heightScales[i].scale.scale;
            scaled.copyTo(res.heightMm, masks[i]);
        }
    // the coarse height refitted to the photo's own shading, the synthesized fine band kept (on the
    // photo as band-limited by photoSmoothMm, like the synthesis: pores and JPEG noise do not lead)
    const cv::Mat& fitPhoto = light.depthSmoothed.empty() ? light.depthPhoto : light.depthSmoothed;
    if (c.opt.shadingFit)
        for (size_t i = 0; i < masks.size(); ++i) {
            const ShadingScale& hs = res.heightScales[i].scale;
            if (c.opt.shadingFitOptions.measuredRegionsOnly && !(hs.estimated && !hs.bounded)) continue;
            const cv::Rect roi = rois[i];
            Intrinsics k = c.in.mapping.camera.intrinsics;
            k.cx -= roi.x;
            k.cy -= roi.y;
            k.width = roi.width;
            k.height = roi.height;
            const cv::Mat fitted = fitHeightToShading(fitPhoto(roi), res.heightMm(roi), masks[i](roi), c.view.depth(roi),
                                                      c.view.normals(roi), k, light.cameraLight, res.mmPerPixel,
                                                      c.opt.shadingFitOptions,
                                                      light.depthSpecular.empty() ? cv::Mat() : light.depthSpecular(roi));
            fitted.copyTo(res.heightMm(roi), masks[i](roi));
        }
    res.secondsDepthScale = secondsSince(t);
}

}  // namespace wrinkle::detail
