// The tracker's hole-edge term (TrackerOptions::holeEdgeWeight): the mouth and eye
// openings are holes in a depth image (no surface the sensor sees inside them),
// and point-to-plane correspondences cannot tell a model whose lips close over
// such a hole from one that opens it: samples that project into the hole have no
// correspondence, and the closed lip slides along the skin around it. Here the
// rig's inner-lip and eyelid landmark vertices are matched to the hole's edge in
// their image column: from the projected vertex, scan toward the vertex's skin
// side (down for the lower lip and lids, up for the upper ones); a hole met
// within holeEdgeGapPx that ends on a valid pixel within holeEdgeMaxPx at a depth
// near the vertex's (an opening inside the face, not the background past the
// chin) means the vertex sits on the wrong side of the opening, and when the
// model's own opening there (to the landmark across it) is narrower than
// holeEdgeOpenRatio times the hole, the vertex's image row is pulled to the far
// edge. A vertex already past the hole, or with no hole on its skin side, or on a
// model opening as wide as the data's, adds nothing: the term only opens what the
// data shows open and the model has closed.
#include <Eigen/Geometry>
#include <cmath>

#include "detail/projective_match.hpp"
#include "tracker_impl.hpp"

namespace wrinkle {

namespace track_detail {

// iBUG 68 (0-based): inner lip upper 61-63 and lower 65-67, upper lids 37, 38, 43, 44,
// lower lids 40, 41, 46, 47. skin = +1: the vertex's skin side is down the image.
const std::vector<HoleRimVertex>& holeRimLandmarks() {
    static const std::vector<HoleRimVertex> k = {
        {61, -1, 67}, {62, -1, 66}, {63, -1, 65}, {65, +1, 63}, {66, +1, 62}, {67, +1, 61},
        {37, -1, 41}, {38, -1, 40}, {43, -1, 47}, {44, -1, 46}, {40, +1, 38}, {41, +1, 37}, {46, +1, 44}, {47, +1, 43},
    };
    return k;
}

double holeEdgeTarget(const cv::Mat& depth, double u, double v, int skin, double z, int gapPx, int maxPx, double maxDepthStep,
                      int* holeLength) {
    const int x = static_cast<int>(std::lround(u));
    int y = static_cast<int>(std::lround(v));
    if (x < 0 || x >= depth.cols || y < 0 || y >= depth.rows) return std::nan("");
    auto valid = [&](int yy) { return depth.at<float>(yy, x) > 0.0f; };
    // Up to gapPx valid pixels before the hole.
    int g = 0;
    while (valid(y)) {
        if (++g > gapPx) return std::nan("");
        y += skin;
        if (y < 0 || y >= depth.rows) return std::nan("");
    }
    // Through the hole to its far edge.
    int len = 0;
    while (!valid(y)) {
        if (++len > maxPx) return std::nan("");
        y += skin;
        if (y < 0 || y >= depth.rows) return std::nan("");
    }
    if (std::abs(depth.at<float>(y, x) - z) > maxDepthStep) return std::nan("");
    if (holeLength) *holeLength = len;
    return y - 0.5 * skin;  // the edge between the last hole pixel and the first valid one
}

}  // namespace track_detail

void Tracker::Impl::addHoleEdges(const cv::Mat& depth, const Intrinsics& k, const Pose& pose, int P, Eigen::MatrixXd& G,
                                 Eigen::VectorXd& h, TrackResult& r) {
    const int L = static_cast<int>(rig.landmarkVertices.size());
    if (L != 68) return;
    const Eigen::Matrix3d R = pose.linear();
    // Turned away from the camera, occlusion holes (beside the nose, past the cheek)
    // lie next to the lids and lips: the rig's +z (out of the face) against the view.
    // The frontal pose is initialRotation; facing = cos(angle between the two +z).
    const double facing = R.col(2).dot(opt.initialRotation.col(2));
    if (facing < std::cos(opt.holeEdgeMaxTurnDeg * M_PI / 180.0)) return;
    Eigen::RowVectorXd a(P + n);
    for (const auto& rim : track_detail::holeRimLandmarks()) {
        auto camera = [&](int l) { return Eigen::Vector3d(pose * (s * landmarks.position(l, alpha))); };
        const Eigen::Vector3d p = camera(rim.landmark), pp = camera(rim.partner);
        if (!(p.z() > 0) || !(pp.z() > 0)) continue;
        const Eigen::Vector2d uv = k.project(p);
        int len = 0;
        const double target = track_detail::holeEdgeTarget(depth, uv.x(), uv.y(), rim.skin, p.z(), opt.holeEdgeGapPx,
                                                     opt.holeEdgeMaxPx, 0.03, &len);
        if (!std::isfinite(target) || len < opt.holeEdgeMinPx) continue;
        // Only a model opening narrower than the data's (closed over it): the hole edge
        // and the rim vertex are not quite the same skin point (grazing-angle holes on
        // the lips' inner surface widen the hole), so matching every opening to the
        // hole over-opens slightly open mouths.
        const double gapModel = std::abs(k.project(pp).y() - uv.y());
        if (opt.holeEdgeOpenRatio > 0 && gapModel >= opt.holeEdgeOpenRatio * len) continue;
        // d v / d p (image row), then through the weights and the pose increments.
        const Eigen::RowVector3d Jv(0.0, k.fy / p.z(), -k.fy * p.y() / (p.z() * p.z()));
        a.tail(n).setZero();
        const std::vector<int>& sh = landmarks.shapes[rim.landmark];
        for (size_t c = 0; c < sh.size(); ++c)
            a[P + sh[c]] = s * Jv.dot(R * landmarks.deltas[rim.landmark].col(static_cast<Eigen::Index>(c)));
        if (P) {  // p + w x p + v: d p / d w = -[p]x, d p / d v = I
            Eigen::Matrix3d px;
            px << 0, -p.z(), p.y(), p.z(), 0, -p.x(), -p.y(), p.x(), 0;
            a.head<3>() = -Jv * px;
            a.segment<3>(3) = Jv;
        }
        const double res = uv.y() - target;
        const double b = a.tail(n).dot(alpha) - res;
        G.noalias() += opt.holeEdgeWeight * a.transpose() * a;
        h.noalias() += opt.holeEdgeWeight * b * a.transpose();
        ++r.holeEdges;
    }
}

}  // namespace wrinkle
