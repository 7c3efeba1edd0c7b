// The tracker's opening-contour term (TrackerOptions::contourWeight): the rig's
// inner boundary loops (eye and mouth openings of a face-area mesh) are pulled in
// the image onto the edges of the holes and depth steps that those openings leave
// in the depth image. Lip and lid shapes move their skin mostly along the surface
// (mouthLowerDown, eyeWide), which the point-to-plane term barely sees, while the
// edge of the opening moves in the image by their full motion.
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>
#include <opencv2/imgproc.hpp>

#include "tracker_impl.hpp"

namespace wrinkle {

namespace track_detail {

std::vector<int> innerBoundaryVertices(const FaceMesh& mesh) {
    // Boundary edges (used by one triangle), grouped into connected loops; every loop
    // but the longest (the outer border) is an opening.
    std::map<std::pair<int, int>, int> edges;
    for (int f = 0; f < mesh.numTriangles(); ++f)
        for (int c = 0; c < 3; ++c) {
            int a = mesh.triangles(f, c), b = mesh.triangles(f, (c + 1) % 3);
            if (a > b) std::swap(a, b);
            ++edges[{a, b}];
        }
    const int V = mesh.numVertices();
    std::vector<std::vector<int>> adj(V);
    for (const auto& [e, count] : edges)
        if (count == 1) adj[e.first].push_back(e.second), adj[e.second].push_back(e.first);
    std::vector<int> comp(V, -1);
    std::vector<std::vector<int>> loops;
    for (int v = 0; v < V; ++v) {
        if (adj[v].empty() || comp[v] >= 0) continue;
        loops.emplace_back();
        std::vector<int> stack{v};
        comp[v] = static_cast<int>(loops.size()) - 1;
        while (!stack.empty()) {
            const int x = stack.back();
            stack.pop_back();
            loops.back().push_back(x);
            for (int y : adj[x])
                if (comp[y] < 0) comp[y] = comp[v], stack.push_back(y);
        }
    }
    if (loops.size() < 2) return {};
    size_t longest = 0;
    for (size_t l = 1; l < loops.size(); ++l)
        if (loops[l].size() > loops[longest].size()) longest = l;
    std::vector<int> out;
    for (size_t l = 0; l < loops.size(); ++l)
        if (l != longest) out.insert(out.end(), loops[l].begin(), loops[l].end());
    std::sort(out.begin(), out.end());
    return out;
}

}  // namespace track_detail

void Tracker::Impl::prepareContour(const cv::Mat& depth) {
    // Edge pixels: valid pixels next to an invalid one or on the near side of a depth
    // step; then the distance to the nearest one and its gradient.
    const float step = static_cast<float>(opt.contourDepthStep);
    cv::Mat notEdge(depth.size(), CV_8U, cv::Scalar(255));
    for (int y = 0; y < depth.rows; ++y) {
        const float* row = depth.ptr<float>(y);
        for (int x = 0; x < depth.cols; ++x) {
            const float z = row[x];
            if (!(z > 0)) continue;
            bool edge = false;
            const int nx[4] = {x - 1, x + 1, x, x}, ny[4] = {y, y, y - 1, y + 1};
            for (int q = 0; q < 4 && !edge; ++q) {
                if (nx[q] < 0 || ny[q] < 0 || nx[q] >= depth.cols || ny[q] >= depth.rows) continue;
                const float zq = depth.ptr<float>(ny[q])[nx[q]];
                edge = !(zq > 0) || zq - z > step;
            }
            if (edge) notEdge.at<unsigned char>(y, x) = 0;
        }
    }
    cv::distanceTransform(notEdge, contourDistance, cv::DIST_L2, cv::DIST_MASK_PRECISE);
}

void Tracker::Impl::addContour(const cv::Mat& depth, const Intrinsics& k, const Pose& pose, int P, Eigen::MatrixXd& G,
                               Eigen::VectorXd& h, TrackResult& r) {
    if (contour.index.empty() || contourDistance.empty()) return;
    contour.update(alpha);
    const Eigen::Matrix3d R = pose.linear();
    const int S = static_cast<int>(contour.index.size());
    Eigen::MatrixXd A(S, P + n);
    Eigen::VectorXd b(S);
    int rows = 0;
    const float gate = static_cast<float>(opt.contourGatePx);
    const cv::Mat& dt = contourDistance;
    for (int j = 0; j < S; ++j) {
        const Eigen::Vector3d p = pose * contour.positions[j].cast<double>();
        if (!(p.z() > 0)) continue;
        const Eigen::Vector2d uv = k.project(p);
        const int u = static_cast<int>(std::floor(uv.x())), v = static_cast<int>(std::floor(uv.y()));
        if (u < 1 || v < 1 || u + 2 >= dt.cols || v + 2 >= dt.rows) continue;
        // Occluded (something valid well in front of the vertex): no evidence.
        const float zd = depth.ptr<float>(v)[u];
        if (zd > 0 && zd < p.z() - opt.contourDepthStep) continue;
        const double fx = uv.x() - u, fy = uv.y() - v;
        auto at = [&](int x, int y) { return static_cast<double>(dt.ptr<float>(y)[x]); };
        auto bil = [&](double x, double y) {
            const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
            const double ax = x - x0, ay = y - y0;
            return (1 - ax) * (1 - ay) * at(x0, y0) + ax * (1 - ay) * at(x0 + 1, y0) + (1 - ax) * ay * at(x0, y0 + 1) +
                   ax * ay * at(x0 + 1, y0 + 1);
        };
        const double d = bil(u + fx, v + fy);
        if (!(d < gate)) continue;
        const Eigen::RowVector2d grad(0.5 * (bil(u + fx + 1, v + fy) - bil(u + fx - 1, v + fy)),
                                      0.5 * (bil(u + fx, v + fy + 1) - bil(u + fx, v + fy - 1)));
        if (grad.norm() < 0.3) continue;  // on a ridge of the distance field (between two edges)
        Eigen::Matrix<double, 2, 3> Jp;
        Jp << k.fx / p.z(), 0, -k.fx * p.x() / (p.z() * p.z()), 0, k.fy / p.z(), -k.fy * p.y() / (p.z() * p.z());
        const Eigen::RowVector3d g = grad * Jp;  // px per metre, camera frame
        const Eigen::RowVector3d gr = g * R;      // px per metre, rig frame
        for (int i = 0; i < n; ++i)
            A(rows, P + i) = gr.x() * contour.deltas(3 * j, i) + gr.y() * contour.deltas(3 * j + 1, i) +
                             gr.z() * contour.deltas(3 * j + 2, i);
        if (P) {
            A.block<1, 3>(rows, 0) = p.cross(g.transpose()).transpose();  // g . (w x p) = w . (p x g)
            A.block<1, 3>(rows, 3) = g;
        }
        b[rows] = A.row(rows).segment(P, n).dot(alpha) - d;
        ++rows;
    }
    r.contourPoints = rows;
    if (rows == 0) return;
    const double w = opt.contourWeight / rows;
    G += w * A.topRows(rows).transpose() * A.topRows(rows);
    h += w * A.topRows(rows).transpose() * b.head(rows);
}

}  // namespace wrinkle
