// Software z-buffer rasterizer: a visibility pass (triangle id + 1/z per pixel,
// screen-space edge functions) followed by a deferred pass that computes
// perspective-correct barycentrics, depth, normals and shading once per pixel.
#include "wrinkle/render/renderer.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>

#include "render/detail_sampling.hpp"
#include "render/detail_tilt.hpp"
#include "wrinkle/error.hpp"

namespace wrinkle {

double resolveMetresPerUnit(const FaceMesh& mesh, double metresPerUnit) {
    if (metresPerUnit > 0 && std::isfinite(metresPerUnit)) return metresPerUnit;
    if (metresPerUnit < 0 || !std::isfinite(metresPerUnit))
        throw InvalidInputError("render: metresPerUnit must be > 0 (or 0 = from mesh units)");
    try {
        return millimetresPerUnit(mesh.units) / 1000.0;
    } catch (const InvalidInputError&) {
        throw InvalidInputError("render: mesh units '" + mesh.units +
                                "' are not known; set RenderOptions::metresPerUnit");
    }
}

cv::Mat RenderResult::depthMillimetres() const {
    cv::Mat out(depth.size(), CV_16U, cv::Scalar(0));
    for (int y = 0; y < depth.rows; ++y) {
        const float* d = depth.ptr<float>(y);
        auto* o = out.ptr<std::uint16_t>(y);
        for (int x = 0; x < depth.cols; ++x) {
            const double mm = std::round(d[x] * 1000.0);
            o[x] = (d[x] > 0 && mm <= 65535.0) ? static_cast<std::uint16_t>(mm) : 0;
        }
    }
    return out;
}

std::string RenderResult::report() const {
    char buf[160];
    std::snprintf(buf, sizeof buf, "render: %dx%d, %d pixels covered, %.1f ms", rgb.cols, rgb.rows, coveredPixels,
                  milliseconds);
    return buf;
}

RenderResult render(const FaceMesh& mesh, const Camera& camera, const RenderOptions& options) {
    return render(mesh, mesh.vertices, camera, options);
}

namespace {

/// Output buffers are recycled between calls on the same thread when the caller
/// no longer holds them (OpenCV refcount 1): fresh 12 MB allocations per frame
/// cost more in page faults than the rasterization itself.
cv::Mat recycled(cv::Mat& cache, int rows, int cols, int type, const cv::Scalar& value) {
    if (cache.empty() || cache.rows != rows || cache.cols != cols || cache.type() != type || !cache.u ||
        CV_XADD(&cache.u->refcount, 0) != 1)
        cache = cv::Mat(rows, cols, type);  // drops our reference; a caller's copy stays intact
    cache.setTo(value);
    return cache;
}

struct BufferCache {
    cv::Mat rgb, depth, normals, triId, bary, mask, invZ;
};

struct ScreenVertex {
    double x = 0, y = 0, invZ = 0;
    bool ok = false;
};

void checkInputs(const FaceMesh& mesh, const Eigen::MatrixX3d& V, const Camera& camera, const RenderOptions& o) {
    if (V.rows() != mesh.numVertices())
        throw InvalidInputError("render: " + std::to_string(V.rows()) + " vertices given for a mesh of " +
                                std::to_string(mesh.numVertices()));
    if (mesh.numTriangles() == 0 || V.rows() == 0) throw InvalidInputError("render: empty mesh");
    if (!V.allFinite()) throw InvalidInputError("render: a vertex is not finite");
    if (mesh.triangles.minCoeff() < 0 || mesh.triangles.maxCoeff() >= mesh.numVertices())
        throw InvalidInputError("render: a triangle refers to a vertex out of range");
    const Intrinsics& K = camera.intrinsics;
    if (K.width <= 0 || K.height <= 0 || K.width > 16384 || K.height > 16384 || !(K.fx > 0) || !(K.fy > 0))
        throw InvalidInputError("render: bad intrinsics (size or focal length)");
    if (o.vertexColors.rows() > 0 && o.vertexColors.rows() != mesh.numVertices())
        throw InvalidInputError("render: vertexColors has " + std::to_string(o.vertexColors.rows()) +
                                " rows for " + std::to_string(mesh.numVertices()) + " vertices");
    if (!o.maskTriangles.empty() && static_cast<int>(o.maskTriangles.size()) != mesh.numTriangles())
        throw InvalidInputError("render: maskTriangles has " + std::to_string(o.maskTriangles.size()) +
                                " flags for " + std::to_string(mesh.numTriangles()) + " triangles");
    if (!o.albedoTexture.empty() && o.albedoTexture.type() != CV_8UC3)
        throw InvalidInputError("render: albedoTexture must be CV_8UC3");
    if (!o.heightMap.empty() && o.heightMap.type() != CV_32F)
        throw InvalidInputError("render: heightMap must be CV_32F (mm)");
    if ((!o.albedoTexture.empty() || !o.heightMap.empty()) && !mesh.hasUvs())
        throw InvalidInputError("render: a texture or height map needs a mesh with UVs");
}

}  // namespace

RenderResult render(const FaceMesh& mesh, const Eigen::MatrixX3d& V, const Camera& camera,
                    const RenderOptions& o) {
    const auto t0 = std::chrono::steady_clock::now();
    checkInputs(mesh, V, camera, o);
    const double scale = resolveMetresPerUnit(mesh, o.metresPerUnit);
    const Intrinsics& K = camera.intrinsics;
    const int W = K.width, H = K.height;
    const int nv = mesh.numVertices(), nf = mesh.numTriangles();

    // Camera-space positions (metres) and screen positions.
    const Eigen::Matrix3d R = camera.worldToCamera.linear();
    const Eigen::Vector3d t = camera.worldToCamera.translation();
    std::vector<Eigen::Vector3d> P(nv);
    std::vector<ScreenVertex> S(nv);
    for (int i = 0; i < nv; ++i) {
        P[i] = R * (scale * V.row(i).transpose()) + t;
        ScreenVertex& s = S[i];
        if (P[i].z() > o.nearPlane) {
            s.invZ = 1.0 / P[i].z();
            s.x = K.fx * P[i].x() * s.invZ + K.cx;
            s.y = K.fy * P[i].y() * s.invZ + K.cy;
            s.ok = true;
        }
    }
    // Normals: the mesh's own when they belong to these vertices, else recomputed.
    const bool ownNormals = mesh.hasNormals() && &V == &mesh.vertices;
    const Eigen::MatrixX3d Nw = ownNormals ? mesh.normals : computeVertexNormals(V, mesh.triangles);

    // Visibility pass.
    thread_local BufferCache cache;
    cv::Mat invZMat = recycled(cache.invZ, H, W, CV_32F, cv::Scalar(0));
    float* invZBuf = invZMat.ptr<float>(0);
    cv::Mat triId = recycled(cache.triId, H, W, CV_32S, cv::Scalar(-1));
    int* ids = triId.ptr<int>(0);
    for (int f = 0; f < nf; ++f) {
        const int a = mesh.triangles(f, 0), b = mesh.triangles(f, 1), c = mesh.triangles(f, 2);
        const ScreenVertex &A = S[a], &B = S[b], &C = S[c];
        if (!A.ok || !B.ok || !C.ok) continue;
        if (o.cullBackFaces && (P[b] - P[a]).cross(P[c] - P[a]).dot(P[a]) >= 0) continue;
        const double area = (B.x - A.x) * (C.y - A.y) - (B.y - A.y) * (C.x - A.x);
        if (std::abs(area) < 1e-12) continue;
        const int x0 = std::max(0, static_cast<int>(std::ceil(std::min({A.x, B.x, C.x}))));
        const int x1 = std::min(W - 1, static_cast<int>(std::floor(std::max({A.x, B.x, C.x}))));
        const int y0 = std::max(0, static_cast<int>(std::ceil(std::min({A.y, B.y, C.y}))));
        const int y1 = std::min(H - 1, static_cast<int>(std::floor(std::max({A.y, B.y, C.y}))));
        if (x0 > x1 || y0 > y1) continue;
        const double inv = 1.0 / area;
        // Normalized edge functions l_k(x, y) = alpha_k + beta_k x + gamma_k y.
        const double b0x = (B.y - C.y) * inv, b0y = (C.x - B.x) * inv;
        const double b1x = (C.y - A.y) * inv, b1y = (A.x - C.x) * inv;
        const double a0 = ((B.x * C.y - C.x * B.y)) * inv;
        const double a1 = ((C.x * A.y - A.x * C.y)) * inv;
        const double eps = -1e-9;
        for (int y = y0; y <= y1; ++y) {
            double l0 = a0 + b0x * x0 + b0y * y, l1 = a1 + b1x * x0 + b1y * y;
            float* zrow = invZBuf + static_cast<size_t>(y) * W;
            int* irow = ids + static_cast<size_t>(y) * W;
            for (int x = x0; x <= x1; ++x, l0 += b0x, l1 += b1x) {
                const double l2 = 1.0 - l0 - l1;
                if (l0 < eps || l1 < eps || l2 < eps) continue;
                const float iz = static_cast<float>(l0 * A.invZ + l1 * B.invZ + l2 * C.invZ);
                if (iz > zrow[x]) {
                    zrow[x] = iz;
                    irow[x] = f;
                }
            }
        }
    }

    // Deferred pass.
    RenderResult r;
    r.triangleId = triId;
    r.rgb = recycled(cache.rgb, H, W, CV_8UC3, cv::Scalar(o.background[0], o.background[1], o.background[2]));
    r.depth = recycled(cache.depth, H, W, CV_32F, cv::Scalar(0));
    r.normals = recycled(cache.normals, H, W, CV_32FC3, cv::Scalar(0, 0, 0));
    r.barycentric = recycled(cache.bary, H, W, CV_32FC3, cv::Scalar(0, 0, 0));
    r.mask = recycled(cache.mask, H, W, CV_8U, cv::Scalar(0));

    std::vector<Eigen::Vector3d> lightDirs;
    std::vector<double> lightI;
    for (const auto& L : o.lights) {
        if (L.towardLight.norm() <= 0) continue;
        lightDirs.push_back(L.towardLight.normalized());
        lightI.push_back(L.intensity);
    }
    detail::HeightGradient hg;
    if (!o.heightMap.empty()) hg = detail::HeightGradient(o.heightMap);
    const bool useUv = mesh.hasUvs() && (!o.heightMap.empty() || !o.albedoTexture.empty());

    for (int y = 0; y < H; ++y) {
        const int* irow = triId.ptr<int>(y);
        for (int x = 0; x < W; ++x) {
            const int f = irow[x];
            if (f < 0) continue;
            const int ia = mesh.triangles(f, 0), ib = mesh.triangles(f, 1), ic = mesh.triangles(f, 2);
            const ScreenVertex &A = S[ia], &B = S[ib], &C = S[ic];
            const double area = (B.x - A.x) * (C.y - A.y) - (B.y - A.y) * (C.x - A.x);
            const double l0 = ((B.x - x) * (C.y - y) - (B.y - y) * (C.x - x)) / area;
            const double l1 = ((C.x - x) * (A.y - y) - (C.y - y) * (A.x - x)) / area;
            const double l2 = 1.0 - l0 - l1;
            const double iz = l0 * A.invZ + l1 * B.invZ + l2 * C.invZ;
            const double w0 = l0 * A.invZ / iz, w1 = l1 * B.invZ / iz, w2 = 1.0 - w0 - w1;
            double z = 1.0 / iz;
            const Eigen::Vector3d Pp = K.unproject(x, y, z);

            // Interpolated camera-space normal, oriented toward the camera.
            const Eigen::Vector3d ng = (P[ib] - P[ia]).cross(P[ic] - P[ia]);
            const bool back = ng.dot(P[ia]) > 0;
            Eigen::Vector3d n = R * (w0 * Nw.row(ia).transpose() + w1 * Nw.row(ib).transpose() +
                                     w2 * Nw.row(ic).transpose());
            if (n.squaredNorm() < 1e-20) n = ng;
            n.normalize();
            if (back) n = -n;

            Eigen::Vector2d uv(0, 0);
            if (useUv) {
                const int ta = mesh.uvTriangles(f, 0), tb = mesh.uvTriangles(f, 1), tc = mesh.uvTriangles(f, 2);
                uv = w0 * mesh.uvs.row(ta).transpose() + w1 * mesh.uvs.row(tb).transpose() +
                     w2 * mesh.uvs.row(tc).transpose();
            }
            Eigen::Vector3d ns = n;  // shading normal
            if (!o.heightMap.empty()) {
                const int ta = mesh.uvTriangles(f, 0), tb = mesh.uvTriangles(f, 1), tc = mesh.uvTriangles(f, 2);
                double h = 0, hu = 0, hv = 0;
                hg.sample(uv.x(), uv.y(), h, hu, hv);
                ns = detail::tiltedNormal(P[ia], P[ib], P[ic], mesh.uvs.row(ta).transpose(), mesh.uvs.row(tb).transpose(),
                                          mesh.uvs.row(tc).transpose(), n, hu, hv);
                if (o.heightDisplacesDepth) z += 1e-3 * h * (back ? -n.z() : n.z());  // along the outward normal
            }

            // Albedo.
            Eigen::Vector3d alb(o.albedo[0], o.albedo[1], o.albedo[2]);
            if (o.vertexColors.rows() > 0) {
                alb = w0 * o.vertexColors.row(ia).transpose() + w1 * o.vertexColors.row(ib).transpose() +
                      w2 * o.vertexColors.row(ic).transpose();
            } else if (!o.albedoTexture.empty()) {
                alb = detail::sampleBgr(o.albedoTexture, uv.x(), uv.y());
            }
            // Lambert + ambient + Blinn-Phong.
            const Eigen::Vector3d view = -Pp.normalized();
            double diffuse = o.ambient, spec = 0;
            for (size_t k = 0; k < lightDirs.size(); ++k) {
                const double nl = ns.dot(lightDirs[k]);
                if (nl <= 0) continue;
                diffuse += lightI[k] * nl;
                if (o.specular > 0) {
                    const Eigen::Vector3d hdir = (lightDirs[k] + view).normalized();
                    const double nh = std::max(0.0, ns.dot(hdir));
                    spec += o.specular * lightI[k] * std::pow(nh, o.shininess);
                }
            }
            cv::Vec3b& px = r.rgb.at<cv::Vec3b>(y, x);
            for (int ch = 0; ch < 3; ++ch)
                px[ch] = cv::saturate_cast<uchar>(255.0 * o.exposure * (alb[ch] * diffuse + spec));

            r.depth.at<float>(y, x) = static_cast<float>(z);
            r.normals.at<cv::Vec3f>(y, x) = cv::Vec3f(static_cast<float>(n.x()), static_cast<float>(n.y()),
                                                      static_cast<float>(n.z()));
            r.barycentric.at<cv::Vec3f>(y, x) =
                cv::Vec3f(static_cast<float>(w0), static_cast<float>(w1), static_cast<float>(w2));
            if (o.maskTriangles.empty() || o.maskTriangles[f]) r.mask.at<uchar>(y, x) = 255;
            ++r.coveredPixels;
        }
    }
    r.milliseconds = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return r;
}

}  // namespace wrinkle
