// The tracker's lid-contour term (TrackerOptions::lidContourWeight): an eye opening is a
// hole in the depth image, and its outline is where the lids are. The lids move mostly along
// the skin (eyeSquint, cheekSquint and eyeWide raise a lid by 2-3 mm while the visible depth
// changes by a fraction of a millimetre that other shapes explain as well), so the
// point-to-plane rows see them poorly; the outline sees them directly, a pixel or more per
// unit weight. The rig's mesh has an opening at each eye (a boundary loop): the model's
// predicted hole in an image column is bounded by the lowest projected point of the upper
// lid (the silhouette of its margin, which folds back into the opening) and the highest of
// the lower lid. Both are taken from a band of vertices around the opening, interpolated
// between the best vertex on each side of the column. By default their middle is pulled to
// the middle of the frame's hole in that column: a sensor that drops the pixels next to a
// depth edge (Kinect v1; the face lab's noise model) widens the hole on both sides, which
// leaves its middle in place but would pull both edges' rows (lidContourEdges) apart.
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>
#include <queue>

#include "gram.hpp"
#include "tracker_impl.hpp"

namespace wrinkle {

namespace track_detail {

namespace {

// The mesh's boundary loops (edges used by one triangle), each as its vertices in order.
std::vector<std::vector<int>> boundaryLoops(const Eigen::MatrixX3i& T, int V, std::vector<std::vector<int>>& neighbours) {
    std::map<std::pair<int, int>, int> uses;
    for (Eigen::Index t = 0; t < T.rows(); ++t)
        for (int e = 0; e < 3; ++e) {
            const int a = T(t, e), b = T(t, (e + 1) % 3);
            ++uses[{std::min(a, b), std::max(a, b)}];
        }
    neighbours.assign(V, {});
    std::vector<std::vector<int>> next(V);
    for (const auto& [e, c] : uses) {
        neighbours[e.first].push_back(e.second), neighbours[e.second].push_back(e.first);
        if (c == 1) next[e.first].push_back(e.second), next[e.second].push_back(e.first);
    }
    std::vector<std::vector<int>> loops;
    std::vector<char> seen(V, 0);
    for (int v0 = 0; v0 < V; ++v0) {
        if (seen[v0] || next[v0].empty()) continue;
        std::vector<int> loop;
        for (int prev = -1, cur = v0; cur >= 0 && !seen[cur];) {
            seen[cur] = 1;
            loop.push_back(cur);
            int nx = -1;
            for (int w : next[cur])
                if (w != prev && !seen[w]) {
                    nx = w;
                    break;
                }
            prev = cur, cur = nx;
        }
        loops.push_back(std::move(loop));
    }
    return loops;
}

}  // namespace

std::vector<LidContour> buildLidContours(const Rig& rig, int rings) {
    std::vector<LidContour> out;
    if (rig.landmarkVertices.size() != 68 || rings < 1) return out;
    const Eigen::MatrixX3d& N = rig.neutral.vertices;
    const int V = rig.numVertices();
    std::vector<std::vector<int>> nb;
    const std::vector<std::vector<int>> loops = boundaryLoops(rig.neutral.triangles, V, nb);
    for (const int first : {36, 42}) {  // iBUG: 36-41 and 42-47, corners first and first + 3
        Eigen::Vector3d c = Eigen::Vector3d::Zero();
        for (int l = first; l < first + 6; ++l) c += N.row(rig.landmarkVertices[l]).transpose();
        c /= 6;
        const Eigen::Vector3d a = N.row(rig.landmarkVertices[first]).transpose();
        const Eigen::Vector3d b = N.row(rig.landmarkVertices[first + 3]).transpose();
        const double width = (b - a).norm();
        if (!(std::abs(b.x() - a.x()) > 0.5 * width)) continue;  // the corners side by side in x
        int best = -1;
        double bestD = 0.5 * width;
        for (size_t i = 0; i < loops.size(); ++i) {
            Eigen::Vector3d m = Eigen::Vector3d::Zero();
            for (int v : loops[i]) m += N.row(v).transpose();
            m /= static_cast<double>(loops[i].size());
            if ((m - c).norm() < bestD) bestD = (m - c).norm(), best = static_cast<int>(i);
        }
        if (best < 0) continue;
        std::vector<int> ring(V, -1);
        std::queue<int> q;
        for (int v : loops[best]) ring[v] = 0, q.push(v);
        while (!q.empty()) {
            const int v = q.front();
            q.pop();
            if (ring[v] >= rings) continue;
            for (int w : nb[v])
                if (ring[w] < 0) ring[w] = ring[v] + 1, q.push(w);
        }
        std::vector<int> up, lo;
        for (int v = 0; v < V; ++v) {
            if (ring[v] < 0) continue;
            const double t = (N(v, 0) - a.x()) / (b.x() - a.x());
            (N(v, 1) > a.y() + t * (b.y() - a.y()) ? up : lo).push_back(v);
        }
        if (up.empty() || lo.empty()) continue;
        LidContour lc;
        lc.upper.build(rig, up);
        lc.lower.build(rig, lo);
        // Only the shapes that move the band (its deltas' columns, in ascending shape order).
        auto pack = [&](const std::vector<int>& vs, Eigen::VectorXf& neutral, Eigen::MatrixXf& deltas,
                        std::vector<int>& shapes) {
            const int K = static_cast<int>(vs.size()), n = rig.numShapes();
            shapes.clear();
            for (int i = 0; i < n; ++i)
                for (int v : vs)
                    if (rig.deltas[i].row(v).squaredNorm() > 0) {
                        shapes.push_back(i);
                        break;
                    }
            neutral.resize(3 * K), deltas.resize(3 * K, static_cast<Eigen::Index>(shapes.size()));
            for (int j = 0; j < K; ++j)
                for (int c = 0; c < 3; ++c) {
                    neutral[3 * j + c] = static_cast<float>(N(vs[j], c));
                    for (size_t m = 0; m < shapes.size(); ++m)
                        deltas(3 * j + c, static_cast<Eigen::Index>(m)) = static_cast<float>(rig.deltas[shapes[m]](vs[j], c));
                }
        };
        pack(up, lc.upperNeutral, lc.upperDeltas, lc.upperShapes);
        pack(lo, lc.lowerNeutral, lc.lowerDeltas, lc.lowerShapes);
        std::vector<int> slot(V, -1), side(V, -1);
        for (size_t j = 0; j < up.size(); ++j) slot[up[j]] = static_cast<int>(j), side[up[j]] = 0;
        for (size_t j = 0; j < lo.size(); ++j) slot[lo[j]] = static_cast<int>(j), side[lo[j]] = 1;
        const Eigen::MatrixX3i& T = rig.neutral.triangles;
        for (Eigen::Index t = 0; t < T.rows(); ++t) {
            const int a0 = T(t, 0), a1 = T(t, 1), a2 = T(t, 2);
            if (side[a0] < 0 || side[a0] != side[a1] || side[a0] != side[a2]) continue;
            (side[a0] == 0 ? lc.upperTriangles : lc.lowerTriangles).emplace_back(slot[a0], slot[a1], slot[a2]);
        }
        for (const auto* tris : {&lc.upperTriangles, &lc.lowerTriangles}) {
            std::vector<Eigen::Vector2i>& es = tris == &lc.upperTriangles ? lc.upperEdges : lc.lowerEdges;
            for (const Eigen::Vector3i& tri : *tris)
                for (int e = 0; e < 3; ++e)
                    es.emplace_back(std::min(tri[e], tri[(e + 1) % 3]), std::max(tri[e], tri[(e + 1) % 3]));
            std::sort(es.begin(), es.end(), [](const Eigen::Vector2i& p, const Eigen::Vector2i& q) {
                return p[0] != q[0] ? p[0] < q[0] : p[1] < q[1];
            });
            es.erase(std::unique(es.begin(), es.end()), es.end());
        }
        lc.cornerA = first, lc.cornerB = first + 3;
        out.push_back(std::move(lc));
    }
    return out;
}

bool lidHoleRun(const cv::Mat& depth, int x, int y0, int y1, double z, double maxDepthStep, int& first, int& last) {
    if (x < 0 || x >= depth.cols || y0 < 0 || y1 >= depth.rows || y1 - y0 < 2) return false;
    int bs = -1, be = -2;
    for (int y = y0, s = -1; y <= y1; ++y) {
        const bool hole = !(depth.at<float>(y, x) > 0.0f);
        if (hole && s < 0) s = y;
        if (s >= 0 && (!hole || y == y1)) {
            const int e = hole ? y : y - 1;
            if (e - s > be - bs) bs = s, be = e;
            s = -1;
        }
    }
    // Bounded inside the window on both sides, by skin near the model's depth.
    if (bs <= y0 || be >= y1) return false;
    if (std::abs(depth.at<float>(bs - 1, x) - z) > maxDepthStep || std::abs(depth.at<float>(be + 1, x) - z) > maxDepthStep)
        return false;
    first = bs, last = be;
    return true;
}

}  // namespace track_detail

void Tracker::Impl::addLidContours(const cv::Mat& depth, const Intrinsics& k, const Pose& pose, int P, Eigen::MatrixXd& G,
                                   Eigen::VectorXd& h, TrackResult& r) {
    const Eigen::Matrix3d R = pose.linear();
    const double facing = R.col(2).dot(opt.initialRotation.col(2));
    if (facing < std::cos(opt.holeEdgeMaxTurnDeg * M_PI / 180.0)) return;
    const int D = P + n;
    // Projected band vertices (image position, camera point), all of a band's in its order.
    Eigen::VectorXf e, af;
    auto project = [&](const Eigen::VectorXf& neutral, const Eigen::MatrixXf& deltas, const std::vector<int>& shapes,
                       std::vector<Eigen::Vector3d>& p, std::vector<Eigen::Vector2d>& uv) {
        af.resize(static_cast<Eigen::Index>(shapes.size()));
        for (size_t m = 0; m < shapes.size(); ++m) af[static_cast<Eigen::Index>(m)] = static_cast<float>(alpha[shapes[m]]);
        e = neutral;
        e.noalias() += deltas * af;
        const int K = static_cast<int>(e.size() / 3);
        p.resize(K), uv.resize(K);
        for (int j = 0; j < K; ++j) {
            p[j] = pose * (s * e.segment<3>(3 * j).cast<double>());
            uv[j] = p[j].z() > 0 ? k.project(p[j]) : Eigen::Vector2d(std::nan(""), std::nan(""));
        }
    };
    // The model's edge in each column: the covered extreme of a lid's triangles on the line
    // u = x (the lowest point of the upper lid, the highest of the lower), on a triangle edge
    // (vertices a, b, a + t (b - a)), as a z-buffer covers the pixel centres on that line.
    struct Edge {
        double v = 0;
        int a = -1, b = -1;
        double t = 0;
    };
    // Every edge of the band's triangles crossing the line is a candidate, each edge once.
    auto edges = [&](const std::vector<Eigen::Vector2i>& es, const std::vector<Eigen::Vector2d>& uv, bool upper, int x0,
                     std::vector<Edge>& col) {
        const int x1 = x0 + static_cast<int>(col.size()) - 1;
        for (const Eigen::Vector2i& ed : es) {
            const Eigen::Vector2d &P0 = uv[ed[0]], &P1 = uv[ed[1]];
            const double lo = std::min(P0.x(), P1.x()), hi = std::max(P0.x(), P1.x());
            // Outside the columns, vertical in the image, or behind the camera (NaN).
            if (!(hi >= x0 && lo <= x1 && hi > lo)) continue;
            const double l = std::max(lo, x0 - 1.0);  // within int range
            int xs = static_cast<int>(l);             // ceil(l) without the library call: truncated, then up
            xs += xs < l;
            const double inv = 1.0 / (P1.x() - P0.x());
            for (int x = std::max(x0, xs); x <= hi && x <= x1; ++x) {
                const double t = (x - P0.x()) * inv;
                const double v = P0.y() + t * (P1.y() - P0.y());
                Edge& best = col[x - x0];
                if (best.a < 0 || (upper ? v > best.v : v < best.v)) best = {v, ed[0], ed[1], t};
            }
        }
    };
    const int maxRows = 256;
    track_detail::RowMatrixXf A = track_detail::RowMatrixXf::Zero(maxRows, D);
    Eigen::VectorXd b(maxRows);
    int rows = 0;
    // Row `rows` += c * d v / d x of band point j (image row; weights, then the pose increments).
    auto addJacobian = [&](const track_detail::LandmarkSet& set, const Eigen::Vector3d& p, int j, double c) {
        const Eigen::RowVector3d Jv(0.0, k.fy / p.z(), -k.fy * p.y() / (p.z() * p.z()));
        const Eigen::RowVector3d JvR = (c * s) * (Jv * R);
        const std::vector<int>& sh = set.shapes[j];
        for (size_t m = 0; m < sh.size(); ++m) {
            const double d = JvR.dot(set.deltas[j].col(static_cast<Eigen::Index>(m)));
            A(rows, P + sh[m]) += static_cast<float>(d);
            b[rows] += d * alpha[sh[m]];
        }
        if (P) {  // p + w x p + v: d p / d w = -[p]x, d p / d v = I
            Eigen::Matrix3d px;
            px << 0, -p.z(), p.y(), p.z(), 0, -p.x(), -p.y(), p.x(), 0;
            const Eigen::RowVector3d jw = -Jv * px;
            for (int i = 0; i < 3; ++i) A(rows, i) += static_cast<float>(c * jw[i]), A(rows, 3 + i) += static_cast<float>(c * Jv[i]);
        }
    };
    std::vector<Eigen::Vector3d> pu, pl;
    std::vector<Eigen::Vector2d> uu, ul;
    std::vector<Edge> top, bottom;
    for (const auto& lid : lids) {
        const Eigen::Vector3d pa = pose * (s * landmarks.position(lid.cornerA, alpha));
        const Eigen::Vector3d pb = pose * (s * landmarks.position(lid.cornerB, alpha));
        if (!(pa.z() > 0) || !(pb.z() > 0)) continue;
        const double ua = k.project(pa).x(), ub = k.project(pb).x();
        const double u0 = std::min(ua, ub), u1 = std::max(ua, ub), margin = opt.lidContourMarginFrac * (u1 - u0);
        const int x0 = static_cast<int>(std::ceil(u0 + margin)), x1 = static_cast<int>(std::floor(u1 - margin));
        if (x1 < x0 || x1 - x0 > maxRows) continue;
        project(lid.upperNeutral, lid.upperDeltas, lid.upperShapes, pu, uu);
        project(lid.lowerNeutral, lid.lowerDeltas, lid.lowerShapes, pl, ul);

        top.assign(x1 - x0 + 1, Edge());
        bottom.assign(x1 - x0 + 1, Edge());
        edges(lid.upperEdges, uu, true, x0, top);
        edges(lid.lowerEdges, ul, false, x0, bottom);
        for (int x = x0; x <= x1 && rows + 2 <= maxRows; x += std::max(1, opt.lidContourColumnStep)) {
            const Edge &et = top[x - x0], &eb = bottom[x - x0];
            if (et.a < 0 || eb.a < 0) continue;
            const int y0 = static_cast<int>(std::floor(std::min(et.v, eb.v))) - opt.holeEdgeGapPx;
            const int y1 = static_cast<int>(std::ceil(std::max(et.v, eb.v))) + opt.holeEdgeGapPx;
            const double z = 0.5 * (pu[et.a].z() + pl[eb.a].z());
            int first = 0, last = 0;
            if (!track_detail::lidHoleRun(depth, x, y0, y1, z, 0.03, first, last)) continue;
            if (last - first + 1 < opt.holeEdgeMinPx) continue;
            // The edges between the hole's end pixels and the skin's (first - 0.5, last + 0.5);
            // each row's right side is J x0 - residual with x0 = [0; alpha].
            if (opt.lidContourEdges) {  // a row per edge
                b[rows] = 0;
                addJacobian(lid.upper, pu[et.a], et.a, 1 - et.t);
                addJacobian(lid.upper, pu[et.b], et.b, et.t);
                b[rows] -= et.v - (first - 0.5);
                ++rows;
                b[rows] = 0;
                addJacobian(lid.lower, pl[eb.a], eb.a, 1 - eb.t);
                addJacobian(lid.lower, pl[eb.b], eb.b, eb.t);
                b[rows] -= eb.v - (last + 0.5);
                ++rows;
            } else {  // one row: the opening's midline, which a dilation of the hole leaves in place
                b[rows] = 0;
                addJacobian(lid.upper, pu[et.a], et.a, 0.5 * (1 - et.t));
                addJacobian(lid.upper, pu[et.b], et.b, 0.5 * et.t);
                addJacobian(lid.lower, pl[eb.a], eb.a, 0.5 * (1 - eb.t));
                addJacobian(lid.lower, pl[eb.b], eb.b, 0.5 * eb.t);
                b[rows] -= 0.5 * (et.v + eb.v) - 0.5 * (first + last);
                ++rows;
            }
            ++r.lidColumns;
        }
    }
    if (rows == 0) return;
    const double w = opt.lidContourWeight;
    Eigen::MatrixXf Gl = Eigen::MatrixXf::Zero(D, D);
    track_detail::addGramLower(A.data(), rows, D, D, Gl);
    G += w * Gl.cast<double>().selfadjointView<Eigen::Lower>().toDenseMatrix();
    h.noalias() += w * (A.topRows(rows).cast<double>().transpose() * b.head(rows));
}

}  // namespace wrinkle
