// Example 4: exemplar extraction (paper 3.1) from a built-in wrinkled scan.
// A procedural skin patch becomes the detailed mesh M_e with its photo as the
// texture T_e; extractExemplars measures the height over a Laplacian-smoothed
// copy of the scan (no smooth face given), bakes H_e and G_e into UV space and
// rotates the crop six times. Prints the correlation of the extracted height
// with the patch's true height.
// Usage: example_04_extract_exemplars [OUT_DIR]
#include <iostream>
#include <opencv2/imgproc.hpp>

#include "wrinkle/exemplar/exemplar_extract.hpp"
#include "wrinkle/facelab/evaluation.hpp"
#include "wrinkle/facelab/skin_scan.hpp"
#include "wrinkle/io/atomic_file.hpp"

int main(int argc, char** argv) {
    const std::string out = argc > 1 ? argv[1] : ".";
    wrinkle::ensureDirectory(out);
    wrinkle::SkinPatchOptions po;
    po.size = 160;  // 40 mm of skin at 0.25 mm per pixel
    po.seed = 3;
    const wrinkle::SkinScan scan = wrinkle::makeSkinScan(wrinkle::makeSkinPatch(po));

    wrinkle::ExemplarSource src;
    src.detail = scan.detail;
    src.texture = scan.texture;
    wrinkle::ExemplarExtractOptions o;
    o.resolution = 160;  // one texel per scan vertex
    o.crops = {{"middle", cv::Rect2d(24, 24, 112, 112), false}};
    wrinkle::ExemplarExtractResult r = wrinkle::extractExemplars(src, o);
    wrinkle::saveExemplarOutput(r, out + "/04_exemplars", true);

    // Score the UV height against the truth away from the sheet's border (smoothing
    // is one-sided there).
    cv::Mat inner = cv::Mat::zeros(r.uv.mask.size(), CV_8U);
    inner(cv::Rect(16, 16, 128, 128)).setTo(255);
    inner &= r.uv.mask;
    const wrinkle::HeightComparison c = wrinkle::compareHeights(r.uv.h, scan.heightMm, inner);
    std::cout << r.report() << "\n" << r.set.size() << " exemplars written to " << out << "/04_exemplars\n"
              << "extracted vs true height: " << c.report() << "\n";
    return r.set.size() == 6 && c.correlation > 0.6 ? 0 : 1;
}
