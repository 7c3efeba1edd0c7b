// Example 6: wrinkle geometry from a height image (paper 3.3, last paragraph).
// Ground-truth wrinkle heights (mm) generated in the UV space of the repository's
// ICT-FaceKit face (data/ict_face.wfm, centimetres) are put on its wrinkle-free mesh: faces over the wrinkles are refined, vertices move
// along their normals, the offsets are Laplacian-smoothed. Prints what moved and
// how closely the displaced vertices follow the true heights.
// Usage: example_06_displace_mesh [OUT_DIR]
#include <cmath>
#include <iostream>

#include "wrinkle/displace/wrinkle_displacement.hpp"
#include "wrinkle/facelab/wrinkle_field.hpp"
#include "wrinkle/geometry/uv_raster.hpp"
#include "wrinkle/io/atomic_file.hpp"
#include "wrinkle/io/mesh_io.hpp"
#include "wrinkle/model/default_data.hpp"

int main(int argc, char** argv) {
    const std::string out = argc > 1 ? argv[1] : ".";
    wrinkle::ensureDirectory(out);
    const wrinkle::Rig rig = wrinkle::loadDefaultFaceModel().rig;  // the neutral is all we use
    wrinkle::WrinkleFieldOptions wo;
    wo.size = 512;
    wo.poreAmplitudeMm = 0;
    const wrinkle::WrinkleField field = wrinkle::generateWrinkleField(rig.neutral, rig.landmarkVertices, wo);

    wrinkle::DisplaceOptions o;
    o.targetEdgePx = 1.5;  // refine until edges span at most 1.5 texels of the height image
    const wrinkle::DisplaceResult r = wrinkle::displaceWrinkles(rig.neutral, field.heightMm, field.mask,
                                                                wrinkle::ImageMapping::throughUv(), o);
    wrinkle::writeMesh(out + "/06_wrinkled.obj", r.mesh);

    // Final offset vs the true height at each displaced vertex's UV.
    const wrinkle::FaceMesh& m = r.mesh;
    std::vector<int> uvOf(m.numVertices(), -1);
    for (int f = 0; f < m.numTriangles(); ++f)
        for (int k = 0; k < 3; ++k) uvOf[m.triangles(f, k)] = m.uvTriangles(f, k);
    double n = 0, sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
    for (int v = 0; v < m.numVertices(); ++v) {
        if (!r.inNeighbourhood[v] || uvOf[v] < 0) continue;
        const Eigen::Vector2d t = wrinkle::uvToTexel(m.uvs.row(uvOf[v]).transpose(), field.heightMm.cols, field.heightMm.rows);
        const double x = r.displacementMm[v], y = wrinkle::sampleBilinear(field.heightMm, t.x(), t.y());
        if (!std::isfinite(y)) continue;
        n += 1, sx += x, sy += y, sxx += x * x, syy += y * y, sxy += x * y;
    }
    const double corr = (sxy / n - sx * sy / (n * n)) /
                        std::sqrt((sxx / n - sx * sx / (n * n)) * (syy / n - sy * sy / (n * n)) + 1e-30);
    std::cout << r.report() << "\n" << field.wrinkles.size() << " true wrinkles; displacement vs true height at "
              << n << " displaced vertices: correlation " << corr << "\nwrote " << out << "/06_wrinkled.obj\n";
    return r.displacedVertices > 0 && corr > 0.8 ? 0 : 1;
}
