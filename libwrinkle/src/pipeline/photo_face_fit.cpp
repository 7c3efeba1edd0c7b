// Pipeline stage for a plain photo: landmarks -> morphable face fit -> mesh + camera.
#include "wrinkle/error.hpp"
#include "wrinkle/pipeline/wrinkle_synth_pipeline.hpp"

namespace wrinkle {

void fitFaceToPhoto(WrinkleSynthInput& in, const FaceModel& model, const FaceFitOptions& options,
                    const DlibLandmarkOptions& landmarkOptions) {
    const std::string what = in.name.empty() ? std::string("photo") : in.name;
    if (in.image.empty()) throw InvalidInputError(what + ": empty image");
    if (!in.landmarks.found()) {
        DlibLandmarkDetector det(landmarkOptions);
        in.landmarks = det.detect(in.image);
    }
    if (!in.landmarks.found())
        throw InvalidInputError(fileMessage(what, "no face landmarks to fit the face model to (" + in.landmarks.reason + ")"));
    FaceFitOptions o = options;
    if ((o.outlineWeight > 0 || o.shadingWeight > 0) && o.image.empty() &&
        (in.image.type() == CV_8UC3 || in.image.type() == CV_8UC1))
        o.image = in.image;  // the face's outline and shading in the photo join the landmarks
    auto fit = std::make_shared<FaceFit>(fitFaceModel(model, in.landmarks, in.image.size(), o));
    in.mesh = fit->mesh;
    in.mapping = ImageMapping::throughCamera(fit->camera);
    in.landmarkVertices = model.rig.landmarkVertices;
    in.faceFit = std::move(fit);
}

}  // namespace wrinkle
