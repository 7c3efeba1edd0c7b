#include "wrinkle/displace/wrinkle_displacement.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "wrinkle/error.hpp"
#include "wrinkle/geometry/mesh_adjacency.hpp"
#include "wrinkle/geometry/subdivision.hpp"
#include "wrinkle/geometry/uv_raster.hpp"
#include "wrinkle/render/renderer.hpp"

namespace wrinkle {

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }
const double kNaN = std::numeric_limits<double>::quiet_NaN();

bool finite2(const Eigen::Vector2d& p) { return std::isfinite(p.x()) && std::isfinite(p.y()); }

/// First UV corner of every vertex (NaN when the vertex has none).
std::vector<Eigen::Vector2d> vertexUvs(const FaceMesh& mesh) {
    std::vector<Eigen::Vector2d> uv(mesh.numVertices(), Eigen::Vector2d(kNaN, kNaN));
    if (!mesh.hasUvs()) return uv;
    for (int f = 0; f < mesh.numTriangles(); ++f)
        for (int k = 0; k < 3; ++k) {
            auto& u = uv[mesh.triangles(f, k)];
            if (!finite2(u)) u = mesh.uvs.row(mesh.uvTriangles(f, k)).transpose();
        }
    return uv;
}

/// Positions in the height image without occlusion test (NaN behind the camera / no UV).
std::vector<Eigen::Vector2d> projectAll(const FaceMesh& mesh, const ImageMapping& m, cv::Size size, double mpu,
                                        std::vector<double>* depth = nullptr) {
    std::vector<Eigen::Vector2d> px(mesh.numVertices(), Eigen::Vector2d(kNaN, kNaN));
    if (depth) depth->assign(mesh.numVertices(), kNaN);
    if (m.space == HeightSpace::Uv) {
        const auto uv = vertexUvs(mesh);
        for (int v = 0; v < mesh.numVertices(); ++v)
            if (finite2(uv[v])) px[v] = uvToTexel(uv[v], size.width, size.height);
        return px;
    }
    for (int v = 0; v < mesh.numVertices(); ++v) {
        Eigen::Vector2d p;
        double z = 0;
        if (m.camera.projectWorld(mpu * mesh.vertices.row(v).transpose(), p, &z) && z > 1e-9) {
            px[v] = p;
            if (depth) (*depth)[v] = z;
        }
    }
    return px;
}

bool inside(const Eigen::Vector2d& p, cv::Size s) {
    return finite2(p) && p.x() >= -0.5 && p.y() >= -0.5 && p.x() <= s.width - 0.5 && p.y() <= s.height - 0.5;
}

cv::Point nearestPixel(const Eigen::Vector2d& p, cv::Size s) {
    return {std::clamp(static_cast<int>(std::lround(p.x())), 0, s.width - 1),
            std::clamp(static_cast<int>(std::lround(p.y())), 0, s.height - 1)};
}

/// Per-pixel triangle ids of `mesh` in the height image (renderer or UV raster).
cv::Mat triangleIds(const FaceMesh& mesh, const ImageMapping& m, cv::Size size, double mpu) {
    if (m.space == HeightSpace::Uv) return rasterizeUv(mesh, size.width, size.height).triangle;
    RenderOptions ro;
    ro.metresPerUnit = mpu;
    ro.specular = 0;
    return render(mesh, m.camera, ro).triangleId;
}

double shapeRoughness(const std::vector<std::vector<int>>& nb, const Eigen::VectorXd& d, const std::vector<bool>& sel) {
    double s = 0;
    long long n = 0;
    for (size_t v = 0; v < nb.size(); ++v) {
        if (!sel[v] || nb[v].empty()) continue;
        double mean = 0;
        for (int j : nb[v]) mean += d[j];
        mean /= double(nb[v].size());
        s += (d[v] - mean) * (d[v] - mean);
        ++n;
    }
    return n ? std::sqrt(s / double(n)) : 0.0;
}

}  // namespace

void DisplaceOptions::validate() const {
    if (!(mmPerUnit >= 0) || !std::isfinite(mmPerUnit)) throw InvalidInputError("displace: mmPerUnit must be >= 0");
    if (neighbourhoodPx < 0 || neighbourhoodPx > 1000) throw InvalidInputError("displace: neighbourhoodPx must be in [0, 1000]");
    if (!(targetEdgePx > 0.05)) throw InvalidInputError("displace: targetEdgePx must be > 0.05 px");
    if (maxRefineIterations < 0 || maxRefineIterations > 10)
        throw InvalidInputError("displace: maxRefineIterations must be in [0, 10]");
    if (refineMarginPx < 0) throw InvalidInputError("displace: refineMarginPx must be >= 0");
    if (!(borderTaperPx >= 0) || !std::isfinite(borderTaperPx)) throw InvalidInputError("displace: borderTaperPx must be >= 0");
    if (!(occlusionToleranceMm > 0)) throw InvalidInputError("displace: occlusionToleranceMm must be > 0");
    if (featherRings < 0) throw InvalidInputError("displace: featherRings must be >= 0");
    if (smoothing.iterations < 0) throw InvalidInputError("displace: smoothing iterations must be >= 0");
    if (!(smoothing.step > 0 && smoothing.step <= 1)) throw InvalidInputError("displace: smoothing step must be in (0, 1]");
}

std::string DisplaceResult::report() const {
    std::ostringstream s;
    s.precision(3);
    s << "displace: " << mesh.numVertices() << " vertices (+" << addedVertices << " in " << refineIterations
      << " refinement rounds), " << displacedVertices << " displaced, " << occludedVertices << " occluded; max height "
      << maxHeightMm << " mm, max displacement " << maxDisplacementMm << " mm (outside neighbourhood " << maxOutsideMm
      << " mm); smoothing moved max " << smoothMaxChangeMm << " mm, mean " << smoothMeanChangeMm << " mm, roughness "
      << roughnessBeforeMm << " -> " << roughnessAfterMm << " mm; " << seconds << " s";
    return s.str();
}

double sampleBilinear(const cv::Mat& img, double x, double y) {
    if (img.empty() || img.type() != CV_32FC1 || !std::isfinite(x) || !std::isfinite(y)) return kNaN;
    if (x < -0.5 || y < -0.5 || x > img.cols - 0.5 || y > img.rows - 0.5) return kNaN;
    x = std::clamp(x, 0.0, double(img.cols - 1));
    y = std::clamp(y, 0.0, double(img.rows - 1));
    const int x0 = std::min(static_cast<int>(x), img.cols - 1), y0 = std::min(static_cast<int>(y), img.rows - 1);
    const int x1 = std::min(x0 + 1, img.cols - 1), y1 = std::min(y0 + 1, img.rows - 1);
    const double fx = x - x0, fy = y - y0;
    const double a = img.at<float>(y0, x0), b = img.at<float>(y0, x1), c = img.at<float>(y1, x0), d = img.at<float>(y1, x1);
    return (1 - fy) * ((1 - fx) * a + fx * b) + fy * ((1 - fx) * c + fx * d);
}

std::vector<Eigen::Vector2d> mapVertices(const FaceMesh& mesh, const ImageMapping& m, cv::Size size, double mmPerUnit,
                                         double tolMm, int* occluded) {
    std::vector<double> z;
    auto px = projectAll(mesh, m, size, mmPerUnit / 1000.0, &z);
    int hidden = 0;
    if (m.space == HeightSpace::Image) {
        RenderOptions ro;
        ro.metresPerUnit = mmPerUnit / 1000.0;
        ro.specular = 0;
        const cv::Mat depth = render(mesh, m.camera, ro).depth;
        const double tol = tolMm / 1000.0;
        for (int v = 0; v < mesh.numVertices(); ++v) {
            if (!inside(px[v], size)) {
                px[v] = Eigen::Vector2d(kNaN, kNaN);
                continue;
            }
            // visible when one of the 4 surrounding pixels sees a surface no nearer than z - tol
            // (or sees background, at the silhouette)
            const int x0 = std::clamp(static_cast<int>(std::floor(px[v].x())), 0, size.width - 1);
            const int y0 = std::clamp(static_cast<int>(std::floor(px[v].y())), 0, size.height - 1);
            bool visible = false;
            for (int dy = 0; dy <= 1 && !visible; ++dy)
                for (int dx = 0; dx <= 1 && !visible; ++dx) {
                    const float d = depth.at<float>(std::min(y0 + dy, size.height - 1), std::min(x0 + dx, size.width - 1));
                    if (d <= 0 || d >= z[v] - tol) visible = true;
                }
            if (!visible) {
                px[v] = Eigen::Vector2d(kNaN, kNaN);
                ++hidden;
            }
        }
    } else {
        for (auto& p : px)
            if (!inside(p, size)) p = Eigen::Vector2d(kNaN, kNaN);
    }
    if (occluded) *occluded = hidden;
    return px;
}

DisplaceResult displaceWrinkles(const FaceMesh& input, const cv::Mat& heightMm, const cv::Mat& wrinkleMask,
                                const ImageMapping& mapping, const DisplaceOptions& o) {
    const auto t0 = Clock::now();
    o.validate();
    input.validate("displace: mesh");
    if (heightMm.empty() || heightMm.type() != CV_32FC1)
        throw InvalidInputError("displace: height image must be a non-empty CV_32F image (mm)");
    if (!cv::checkRange(heightMm)) throw InvalidInputError("displace: height image has non-finite values");
    if (!wrinkleMask.empty() && (wrinkleMask.type() != CV_8UC1 || wrinkleMask.size() != heightMm.size()))
        throw InvalidInputError("displace: wrinkle mask must be CV_8U of the height image's size");
    const cv::Size size = heightMm.size();
    if (mapping.space == HeightSpace::Image) {
        const auto& k = mapping.camera.intrinsics;
        if (k.width != size.width || k.height != size.height)
            throw InvalidInputError("displace: height image is " + std::to_string(size.width) + "x" +
                                    std::to_string(size.height) + " but the camera is " + std::to_string(k.width) + "x" +
                                    std::to_string(k.height));
    } else if (!input.hasUvs()) {
        throw InvalidInputError("displace: the mesh has no UVs, so a texture-space height image cannot be mapped");
    }
    DisplaceResult r;
    r.mmPerUnit = o.mmPerUnit > 0 ? o.mmPerUnit : millimetresPerUnit(input.units);
    const double mpu = r.mmPerUnit / 1000.0;  // metres per unit
    r.inputVertices = input.numVertices();

    // wrinkle neighbourhood (and the wider area whose faces are refined)
    cv::Mat hood = wrinkleMask.empty() ? cv::Mat(size, CV_8U, cv::Scalar(255)) : (wrinkleMask != 0);
    if (o.neighbourhoodPx > 0) {
        const int k = 2 * o.neighbourhoodPx + 1;
        cv::dilate(hood, hood, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(k, k)));
    }
    cv::Mat cover = hood.clone();
    if (o.refineMarginPx > 0) {
        const int k = 2 * o.refineMarginPx + 1;
        cv::dilate(hood, cover, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(k, k)));
    }

    // distance to the neighbourhood's border, for the taper
    cv::Mat borderDist;
    if (o.borderTaperPx > 0) {
        cv::Mat padded;
        cv::copyMakeBorder(hood, padded, 1, 1, 1, 1, cv::BORDER_CONSTANT, 0);  // the image edge is no border
        padded(cv::Rect(0, 0, padded.cols, 1)) = 255;
        padded(cv::Rect(0, padded.rows - 1, padded.cols, 1)) = 255;
        padded(cv::Rect(0, 0, 1, padded.rows)) = 255;
        padded(cv::Rect(padded.cols - 1, 0, 1, padded.rows)) = 255;
        cv::distanceTransform(padded, borderDist, cv::DIST_L2, cv::DIST_MASK_PRECISE);
        borderDist = borderDist(cv::Rect(1, 1, size.width, size.height)).clone();
    }

    // 1) refinement
    FaceMesh cur = input;
    Eigen::MatrixX3d normals = input.hasNormals() ? input.normals : computeVertexNormals(input.vertices, input.triangles);
    cur.normals.resize(0, 3);
    const auto tRefine = Clock::now();
    for (int it = 0; o.refine && it < o.maxRefineIterations && cv::countNonZero(hood) > 0; ++it) {
        const auto px = projectAll(cur, mapping, size, mpu);
        const cv::Mat ids = triangleIds(cur, mapping, size, mpu);
        std::vector<bool> covering(cur.numTriangles(), false);
        for (int y = 0; y < size.height; ++y) {
            const int* idRow = ids.ptr<int>(y);
            const uchar* cRow = cover.ptr<uchar>(y);
            for (int x = 0; x < size.width; ++x)
                if (cRow[x] && idRow[x] >= 0 && idRow[x] < cur.numTriangles()) covering[idRow[x]] = true;
        }
        std::vector<bool> split(cur.numTriangles(), false);
        int nsplit = 0;
        for (int f = 0; f < cur.numTriangles(); ++f) {
            bool any = covering[f], ok = true;
            double longest = 0;
            for (int k = 0; k < 3; ++k) {
                const auto& a = px[cur.triangles(f, k)];
                const auto& b = px[cur.triangles(f, (k + 1) % 3)];
                if (!finite2(a) || !finite2(b)) { ok = false; break; }
                longest = std::max(longest, (a - b).norm());
                if (!any && inside(a, size) && cover.at<uchar>(nearestPixel(a, size))) any = true;
            }
            if (ok && any && longest > o.targetEdgePx) {
                split[f] = true;
                ++nsplit;
            }
        }
        if (nsplit == 0) break;
        // a 1-to-4 split adds about 1.5 vertices per face
        if (cur.numVertices() + 2LL * nsplit > o.maxVertices) break;
        SubdivisionOptions so;
        so.scheme = SubdivisionScheme::Midpoint;
        so.iterations = 1;
        SubdivisionResult sub = subdivide(cur, so, split);
        Eigen::MatrixXd n = interpolateToSubdivided(sub, Eigen::MatrixXd(normals));
        for (int v = 0; v < n.rows(); ++v) {
            const double len = n.row(v).norm();
            if (len > 1e-12) n.row(v) /= len;
        }
        normals = n;
        cur = std::move(sub.mesh);
        cur.normals.resize(0, 3);
        ++r.refineIterations;
    }
    r.addedVertices = cur.numVertices() - input.numVertices();
    r.secondsRefine = since(tRefine);

    // 2) mapping and displacement along the normals
    const auto tMap = Clock::now();
    const int nv = cur.numVertices();
    r.pixel = mapVertices(cur, mapping, size, r.mmPerUnit, o.occlusionToleranceMm, &r.occludedVertices);
    r.heightMm = Eigen::VectorXd::Zero(nv);
    r.inNeighbourhood.assign(nv, false);
    Eigen::MatrixXd offset = Eigen::MatrixXd::Zero(nv, 3);
    for (int v = 0; v < nv; ++v) {
        if (!finite2(r.pixel[v])) continue;
        ++r.mappedVertices;
        if (!hood.at<uchar>(nearestPixel(r.pixel[v], size))) continue;
        r.inNeighbourhood[v] = true;
        ++r.displacedVertices;
        double h = sampleBilinear(heightMm, r.pixel[v].x(), r.pixel[v].y());
        if (!std::isfinite(h)) h = 0;
        if (!borderDist.empty()) {
            const double t = std::clamp(
                (sampleBilinear(borderDist, r.pixel[v].x(), r.pixel[v].y()) - 0.5) / o.borderTaperPx, 0.0, 1.0);
            h *= t * t * (3 - 2 * t);
        }
        r.heightMm[v] = h;
        r.maxHeightMm = std::max(r.maxHeightMm, std::abs(h));
        offset.row(v) = (h / r.mmPerUnit) * normals.row(v);
    }
    r.secondsMap = since(tMap);

    // 3) Laplacian smoothing restricted to and feathered around the displaced area
    const auto tSmooth = Clock::now();
    const auto nb = vertexNeighbours(cur.triangles, nv);
    Eigen::VectorXd along(nv);
    for (int v = 0; v < nv; ++v) along[v] = offset.row(v).dot(normals.row(v)) * r.mmPerUnit;
    r.roughnessBeforeMm = shapeRoughness(nb, along, r.inNeighbourhood);
    Eigen::MatrixX3d finalV = cur.vertices + offset;
    if (o.smoothing.iterations > 0 && r.displacedVertices > 0) {
        // feathered weights (as featherWeights()), then smoothing on the submesh of the
        // faces around weighted vertices only: same answer, cost independent of the mesh size
        const auto ring = ringDistance(nb, r.inNeighbourhood, o.featherRings);
        std::vector<int> subIndex(nv, -1), subVertex;
        for (int v = 0; v < nv; ++v)
            if (ring[v] <= o.featherRings) {
                subIndex[v] = int(subVertex.size());
                subVertex.push_back(v);
            }
        const int nsel = int(subVertex.size());
        std::vector<Eigen::Vector3i> subTris;
        for (int f = 0; f < cur.numTriangles(); ++f) {
            const Eigen::Vector3i t = cur.triangles.row(f);
            if (subIndex[t[0]] < 0 && subIndex[t[1]] < 0 && subIndex[t[2]] < 0) continue;
            for (int k = 0; k < 3; ++k)
                if (subIndex[t[k]] < 0) {
                    subIndex[t[k]] = int(subVertex.size());
                    subVertex.push_back(t[k]);  // fixed one-ring vertex (weight 0)
                }
            subTris.emplace_back(subIndex[t[0]], subIndex[t[1]], subIndex[t[2]]);
        }
        const int ns = int(subVertex.size());
        Eigen::MatrixX3d sv(ns, 3);
        Eigen::MatrixX3i st(int(subTris.size()), 3);
        Eigen::MatrixXd sf(ns, 3);
        Eigen::VectorXd sw = Eigen::VectorXd::Zero(ns);
        for (int i = 0; i < ns; ++i) {
            const int v = subVertex[i];
            sv.row(i) = cur.vertices.row(v);
            if (o.smoothTarget == SmoothTarget::Displacement) sf.row(i) = offset.row(v);
            else sf.row(i) = finalV.row(v);
            if (i < nsel) sw[i] = 1.0 - double(ring[v]) / double(o.featherRings + 1);
        }
        for (int f = 0; f < st.rows(); ++f) st.row(f) = subTris[f].transpose();
        // mesh boundary vertices stay fixed as in the full mesh (fixBoundary)
        LaplacianSmoothOptions so = o.smoothing;
        if (so.fixBoundary) {
            const auto fullBoundary = boundaryVertices(cur.triangles, nv);
            for (int i = 0; i < nsel; ++i)
                if (fullBoundary[subVertex[i]]) sw[i] = 0;
            so.fixBoundary = false;  // the submesh's own rim is the weight-0 ring
        }
        const LaplacianSmoothResult s =
            laplacianSmooth(o.smoothTarget == SmoothTarget::Displacement ? sv : Eigen::MatrixX3d(sf), st, sf, so, sw);
        for (int i = 0; i < nsel; ++i) {
            const int v = subVertex[i];
            finalV.row(v) = o.smoothTarget == SmoothTarget::Displacement
                                ? Eigen::RowVector3d(cur.vertices.row(v) + s.values.row(i))
                                : Eigen::RowVector3d(s.values.row(i));
        }
        r.smoothMaxChangeMm = s.maxChange * r.mmPerUnit;
        r.smoothMeanChangeMm = s.meanChange * r.mmPerUnit;
    }
    r.displacementMm = Eigen::VectorXd::Zero(nv);
    for (int v = 0; v < nv; ++v) {
        const Eigen::RowVector3d d = finalV.row(v) - cur.vertices.row(v);
        r.displacementMm[v] = d.dot(normals.row(v)) * r.mmPerUnit;
        const double mag = d.norm() * r.mmPerUnit;
        r.maxDisplacementMm = std::max(r.maxDisplacementMm, mag);
        if (!r.inNeighbourhood[v]) r.maxOutsideMm = std::max(r.maxOutsideMm, mag);
    }
    r.roughnessAfterMm = shapeRoughness(nb, r.displacementMm, r.inNeighbourhood);
    r.secondsSmooth = since(tSmooth);

    r.refined = cur;
    r.refined.normals = normals;
    r.mesh = std::move(cur);
    r.mesh.vertices = finalV;
    updateNormals(r.mesh);
    r.seconds = since(t0);
    return r;
}

}  // namespace wrinkle
