// Neutral and expression fits of rig construction (paper section 4).
#include "wrinkle/blendshape/expression_fit.hpp"

#include <chrono>
#include <sstream>

#include "blendshape/detail_scan_hit.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/geometry/laplacian_smoothing.hpp"

namespace wrinkle {

using detail::toCamera;
using detail::toTemplate;

std::string NeutralFitResult::report() const {
    std::ostringstream s;
    s << "neutral fit: " << (usedLandmarks ? "landmark" : "frontal-guess") << " start, rigid rms " << rigidRmsMm
      << " mm, model rms " << modelRmsMm << " mm (" << identity.size() << " identity modes), registration rms "
      << registrationRmsMm << " mm, refinement "
      << refineOffsetMm << " mm";
    return s.str();
}

std::string ExpressionFitResult::report() const {
    std::ostringstream s;
    s << "expression fit: weights rms " << weightsRmsMm << " mm, registration rms " << registrationRmsMm
      << " mm, refinement " << refineOffsetMm << " mm, " << seconds << " s";
    return s.str();
}

namespace {

double metresPerUnitOf(const RigTemplate& t) {
    try {
        return millimetresPerUnit(t.rig.neutral.units) / 1000.0;
    } catch (const InvalidInputError&) {
        throw InvalidInputError("template '" + t.name + "': units '" + t.rig.neutral.units +
                                "' unknown (need mm, cm or m)");
    }
}

// Cluster-rigid registration of the part of `C` (camera frame, metres) that sees the
// scan; the displacement is diffused to the rest. Returns the new positions.
Eigen::MatrixX3d registerOntoScan(const Eigen::MatrixX3d& C, const Eigen::MatrixX3i& F, const ScanTarget& scan,
                                  const std::vector<int>& landmarkVertices, const NonrigidRegistrationOptions& opt,
                                  double maxDistanceMm, double* rmsMm) {
    const int nv = static_cast<int>(C.rows());
    std::vector<int> sub(nv, -1);
    std::vector<int> back;
    for (int i = 0; i < nv; ++i)
        if (detail::hitScan(scan, C.row(i).transpose(), 1e-3 * maxDistanceMm).ok) {
            sub[i] = static_cast<int>(back.size());
            back.push_back(i);
        }
    std::vector<Eigen::Vector3i> tris;
    for (int f = 0; f < F.rows(); ++f)
        if (sub[F(f, 0)] >= 0 && sub[F(f, 1)] >= 0 && sub[F(f, 2)] >= 0)
            tris.emplace_back(sub[F(f, 0)], sub[F(f, 1)], sub[F(f, 2)]);
    if (tris.size() < 50) return C;
    FaceMesh m;
    m.units = "m";
    m.vertices.resize(static_cast<Eigen::Index>(back.size()), 3);
    for (size_t i = 0; i < back.size(); ++i) m.vertices.row(static_cast<Eigen::Index>(i)) = C.row(back[i]);
    m.triangles.resize(static_cast<Eigen::Index>(tris.size()), 3);
    for (size_t i = 0; i < tris.size(); ++i) m.triangles.row(static_cast<Eigen::Index>(i)) = tris[i].transpose();
    std::vector<RegistrationLandmark> lms;
    for (size_t k = 17; k < landmarkVertices.size() && k < scan.landmarks.size(); ++k)
        if (scan.landmarkValid[k] && sub[landmarkVertices[k]] >= 0)
            lms.push_back({sub[landmarkVertices[k]], scan.landmarks[k]});
    NonrigidRegistrationOptions ro = opt;
    ro.sharedConnectivity = false;
    ro.initialRigid = false;
    const NonrigidRegistrationResult r = registerNonrigid(m, scan.mesh, ro, lms);
    if (rmsMm) *rmsMm = 1000.0 * r.inlierRms;
    // Displacements: exact on the registered part, diffused (normalized) elsewhere.
    Eigen::MatrixXd field = Eigen::MatrixXd::Zero(nv, 4);
    for (size_t i = 0; i < back.size(); ++i) {
        field.block<1, 3>(back[i], 0) = r.vertices.row(static_cast<Eigen::Index>(i)) - m.vertices.row(static_cast<Eigen::Index>(i));
        field(back[i], 3) = 1.0;
    }
    LaplacianSmoothOptions lo;
    lo.iterations = 30;
    lo.fixBoundary = false;
    const Eigen::MatrixXd sm = laplacianSmooth(C, F, field, lo).values;
    Eigen::MatrixX3d out = C;
    for (int i = 0; i < nv; ++i) {
        if (sub[i] >= 0) out.row(i) += field.block<1, 3>(i, 0);
        else if (sm(i, 3) > 1e-3) out.row(i) += sm.block<1, 3>(i, 0) / sm(i, 3) * std::min(1.0, sm(i, 3) / 0.3);
    }
    return out;
}

}  // namespace

NeutralFitResult fitNeutral(const RigTemplate& templ, const ScanTarget& scan, const NeutralFitOptions& o) {
    const double s = metresPerUnitOf(templ);
    const FaceMesh& T = templ.rig.neutral;
    T.validate("template '" + templ.name + "' neutral");
    NeutralFitResult res;
    Pose p0;
    res.usedLandmarks = poseFromLandmarks(T.vertices, templ.rig.landmarkVertices, s, scan, p0);
    if (!res.usedLandmarks) p0 = frontalGuessPose(T.vertices, s, scan);
    const ModelFitResult rigid =
        fitLinearModel(T.vertices, {}, T.triangles, s, p0, scan, templ.rig.landmarkVertices, o.rigid, templ.fitVertices);
    res.rigidRmsMm = rigid.rmsMm;
    // Without identity modes, a generic shape model: anisotropic scale about the centroid
    // along x, y and z (people differ most in head width, face height and depth).
    std::vector<Eigen::MatrixX3d> scaleModes;
    if (templ.identityModes.empty() && o.scaleModes) {
        const Eigen::RowVector3d c = T.vertices.colwise().mean();
        for (int a = 0; a < 3; ++a) {
            Eigen::MatrixX3d m = Eigen::MatrixX3d::Zero(T.numVertices(), 3);
            m.col(a) = T.vertices.col(a).array() - c[a];
            scaleModes.push_back(m);
        }
    }
    static const std::vector<Eigen::MatrixX3d> none;
    const auto& modes = !o.useIdentityModes ? none : templ.identityModes.empty() ? scaleModes : templ.identityModes;
    const ModelFitResult model = fitLinearModel(T.vertices, modes, T.triangles, s, rigid.pose, scan,
                                                templ.rig.landmarkVertices, o.identity, templ.fitVertices);
    if (model.correspondences < 100)
        throw InvalidInputError("neutral fit: only " + std::to_string(model.correspondences) +
                                " template points found the neutral scan (is the face in view?)");
    res.modelRmsMm = model.rmsMm;
    res.identity = model.coefficients;
    res.pose = model.pose;
    Eigen::MatrixX3d C = toCamera(model.vertices, model.pose, s);
    if (o.nonrigid)
        C = registerOntoScan(C, T.triangles, scan, templ.rig.landmarkVertices, o.registration,
                             o.registrationMaxDistanceMm, &res.registrationRmsMm);
    if (o.refine) C = refineAlongNormals(C, T.triangles, scan, o.refinement, &res.refineOffsetMm);
    res.neutral = T;
    res.neutral.vertices = toTemplate(C, model.pose, s);
    updateNormals(res.neutral);
    return res;
}

ExpressionFitResult fitExpression(const RigTemplate& templ, const NeutralFitResult& neutral, const std::string& name,
                                  const ScanTarget& scan, const ExpressionFitOptions& o) {
    const auto t0 = std::chrono::steady_clock::now();
    const double s = metresPerUnitOf(templ);
    const Eigen::MatrixX3i& F = templ.rig.neutral.triangles;
    if (neutral.neutral.numVertices() != templ.rig.numVertices())
        throw InvalidInputError("fitExpression: the fitted neutral has " + std::to_string(neutral.neutral.numVertices()) +
                                " vertices, the template " + std::to_string(templ.rig.numVertices()));
    ExpressionFitResult res;
    Eigen::MatrixX3d base = neutral.neutral.vertices;
    Eigen::MatrixX3d d;
    const bool seeded = o.init == ExpressionInit::TemplateDelta && templateDelta(templ.rig, name, d);
    if (seeded) base += d;
    Pose pose = neutral.pose;
    static const std::vector<Eigen::MatrixX3d> none;
    const bool weights = o.fitTemplateWeights && templ.rig.numShapes() > 0;
    const ModelFitResult wf = fitLinearModel(base, weights ? templ.rig.deltas : none, F, s, pose, scan,
                                             templ.rig.landmarkVertices, o.weights, templ.fitVertices);
    if (wf.correspondences >= 100) {
        base = wf.vertices;
        pose = wf.pose;
        res.templateWeights = wf.coefficients;
    }
    res.weightsRmsMm = wf.rmsMm;
    Eigen::MatrixX3d C = toCamera(base, pose, s);
    if (o.nonrigid || !seeded) C = registerOntoScan(C, F, scan, templ.rig.landmarkVertices, o.registration, o.registrationMaxDistanceMm,
                             &res.registrationRmsMm);
    if (o.refine) C = refineAlongNormals(C, F, scan, o.refinement, &res.refineOffsetMm);
    res.vertices = toTemplate(C, pose, s);
    res.pose = pose;
    res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return res;
}

}  // namespace wrinkle
