// glTF 2.0 export of a rig with morph targets and an optional animation (tinygltf).
// This file holds the one TINYGLTF_IMPLEMENTATION of the library.
#include "wrinkle/blendshape/rig_io.hpp"

#include <Eigen/Geometry>
#include <cstring>
#include <filesystem>
#include <map>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "wrinkle/wrinklemap/wrinkle_map.hpp"
#include "wrinkle/error.hpp"
#include "io/png_codec.hpp"
#include "wrinkle/io/atomic_file.hpp"

#define TINYGLTF_IMPLEMENTATION
#define TINYGLTF_NO_STB_IMAGE
#define TINYGLTF_NO_STB_IMAGE_WRITE
#define TINYGLTF_NO_EXTERNAL_IMAGE
#include <tiny_gltf.h>

namespace wrinkle {

std::string GltfExportResult::report() const {
    std::ostringstream s;
    s << "glTF: " << vertices << " vertices, " << targets << " morph targets, " << frames << " animation frames, "
      << bytes << " bytes of buffer";
    if (wrinkleMaps > 0) s << ", " << wrinkleMaps << " wrinkle maps as textures";
    return s.str();
}

namespace {

bool endsWith(const std::string& s, const std::string& suffix) {
    return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// Appends raw data to buffer 0 as a new buffer view (4-byte aligned) and an accessor.
struct Builder {
    tinygltf::Model& model;
    std::vector<unsigned char>& data;

    int addView(const void* bytes, size_t size, int target) {
        while (data.size() % 4) data.push_back(0);
        tinygltf::BufferView v;
        v.buffer = 0;
        v.byteOffset = data.size();
        v.byteLength = size;
        if (target) v.target = target;
        const auto* p = static_cast<const unsigned char*>(bytes);
        data.insert(data.end(), p, p + size);
        model.bufferViews.push_back(v);
        return static_cast<int>(model.bufferViews.size()) - 1;
    }
    // Float accessor of `count` elements with `comps` components (type SCALAR/VEC2/VEC3/VEC4).
    int addFloats(const std::vector<float>& values, int comps, int target, bool minMax) {
        tinygltf::Accessor a;
        a.bufferView = addView(values.data(), values.size() * sizeof(float), target);
        a.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
        a.count = values.size() / comps;
        a.type = comps == 1 ? TINYGLTF_TYPE_SCALAR : comps == 2 ? TINYGLTF_TYPE_VEC2 : comps == 3 ? TINYGLTF_TYPE_VEC3
                                                                                                 : TINYGLTF_TYPE_VEC4;
        if (minMax && a.count > 0) {
            a.minValues.assign(comps, std::numeric_limits<double>::infinity());
            a.maxValues.assign(comps, -std::numeric_limits<double>::infinity());
            for (size_t i = 0; i < values.size(); ++i) {
                a.minValues[i % comps] = std::min(a.minValues[i % comps], static_cast<double>(values[i]));
                a.maxValues[i % comps] = std::max(a.maxValues[i % comps], static_cast<double>(values[i]));
            }
        }
        model.accessors.push_back(a);
        return static_cast<int>(model.accessors.size()) - 1;
    }
};

// PNG bytes of an 8-bit image (OpenCV order: BGR / BGRA).
std::vector<unsigned char> encodePng(const cv::Mat& img) {
    try {
        return detail::encodePng(img, 6, false, "exportGltf: wrinkle map texture");
    } catch (const Error& e) {
        throw IoError(std::string("exportGltf: could not encode a wrinkle map texture as PNG: ") + e.what());
    }
}

// Adds a PNG image + texture (linear filtering, clamped) and returns the texture index.
int addPngTexture(tinygltf::Model& model, Builder& b, const cv::Mat& img, const std::string& name) {
    const std::vector<unsigned char> png = encodePng(img);
    tinygltf::Image im;
    im.name = name;
    im.mimeType = "image/png";
    im.bufferView = b.addView(png.data(), png.size(), 0);
    model.images.push_back(im);
    if (model.samplers.empty()) {
        tinygltf::Sampler s;
        s.magFilter = TINYGLTF_TEXTURE_FILTER_LINEAR;
        s.minFilter = TINYGLTF_TEXTURE_FILTER_LINEAR;
        s.wrapS = TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE;
        s.wrapT = TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE;
        model.samplers.push_back(s);
    }
    tinygltf::Texture t;
    t.name = name;
    t.sampler = 0;
    t.source = static_cast<int>(model.images.size()) - 1;
    model.textures.push_back(t);
    return static_cast<int>(model.textures.size()) - 1;
}

// One wrinkle map as two textures (displacement RGBA8 16-bit code + mask, 8-bit
// normals) and its extras entry.
tinygltf::Value addWrinkleMap(tinygltf::Model& model, Builder& b, const WrinkleMap& m, int target, const FaceMesh& mesh,
                              int maxSide) {
    cv::Mat D = m.displacementMm, M = m.mask.empty() ? cv::Mat(D.size(), CV_8U, cv::Scalar(255)) : m.mask;
    double pitch = m.mmPerTexel;
    if (D.cols > maxSide || D.rows > maxSide) {
        const double f = double(maxSide) / std::max(D.cols, D.rows);
        const cv::Size s(std::max(1, int(std::lround(D.cols * f))), std::max(1, int(std::lround(D.rows * f))));
        cv::resize(D, D, s, 0, 0, cv::INTER_AREA);
        cv::resize(M, M, s, 0, 0, cv::INTER_AREA);
        pitch /= f;
    }
    double lo = 0, hi = 0;
    cv::minMaxLoc(D, &lo, &hi);
    const double maxAbs = std::max({std::abs(lo), std::abs(hi), 1e-6});
    const double offset = -maxAbs, scale = 2.0 * maxAbs / 65535.0;
    cv::Mat rgba(D.size(), CV_8UC4);
    for (int y = 0; y < D.rows; ++y)
        for (int x = 0; x < D.cols; ++x) {
            const long code = std::clamp(std::lround((D.at<float>(y, x) - offset) / scale), 0L, 65535L);
            rgba.at<cv::Vec4b>(y, x) = cv::Vec4b(M.at<uchar>(y, x), static_cast<uchar>(code & 255),
                                                 static_cast<uchar>(code >> 8), 255);  // BGRA: B = mask, G = low, R = high
        }
    const cv::Mat n16 = tangentNormalMap(D, mesh);
    cv::Mat n8;
    n16.convertTo(n8, CV_8U, 255.0 / 65535.0);
    tinygltf::Value::Object e;
    e["name"] = tinygltf::Value(m.name);
    e["target"] = tinygltf::Value(target);
    e["displacementTexture"] = tinygltf::Value(addPngTexture(model, b, rgba, m.name + "_displacement"));
    e["normalTexture"] = tinygltf::Value(addPngTexture(model, b, n8, m.name + "_normal"));
    e["width"] = tinygltf::Value(D.cols);
    e["height"] = tinygltf::Value(D.rows);
    e["mmPerTexel"] = tinygltf::Value(pitch);
    e["maxAbsMm"] = tinygltf::Value(maxAbs);
    tinygltf::Value::Object dec;
    dec["offsetMm"] = tinygltf::Value(offset);
    dec["scaleMm"] = tinygltf::Value(scale);
    e["decode"] = tinygltf::Value(dec);
    return tinygltf::Value(e);
}

void checkAnimation(const Rig& rig, const RigAnimation& an) {
    const size_t n = an.times.size();
    if (n == 0) throw InvalidInputError("exportGltf: animation '" + an.name + "' has no frames");
    if (an.weights.size() != n)
        throw InvalidInputError("exportGltf: animation has " + std::to_string(n) + " times but " +
                                std::to_string(an.weights.size()) + " weight vectors");
    if (!an.headPoses.empty() && an.headPoses.size() != n)
        throw InvalidInputError("exportGltf: animation has " + std::to_string(n) + " times but " +
                                std::to_string(an.headPoses.size()) + " head poses");
    for (size_t i = 0; i < n; ++i) {
        if (!std::isfinite(an.times[i]) || (i > 0 && !(an.times[i] > an.times[i - 1])))
            throw InvalidInputError("exportGltf: animation times must be finite and strictly increasing (frame " +
                                    std::to_string(i) + ")");
        if (an.weights[i].size() != rig.numShapes() || !an.weights[i].allFinite())
            throw InvalidInputError("exportGltf: frame " + std::to_string(i) + " has " +
                                    std::to_string(an.weights[i].size()) + " weights (finite), the rig " +
                                    std::to_string(rig.numShapes()) + " shapes");
        if (!an.headPoses.empty() && !an.headPoses[i].matrix().allFinite())
            throw InvalidInputError("exportGltf: head pose of frame " + std::to_string(i) + " is not finite");
    }
}

}  // namespace

GltfExportResult exportGltf(const std::string& path, const Rig& rig, const GltfExportOptions& options,
                            const RigAnimation* animation) {
    rig.validate("exportGltf");
    if (animation) checkAnimation(rig, *animation);
    double scale = options.metresPerUnit;
    if (!(scale > 0)) scale = rig.neutral.units == "unknown" ? 1.0 : millimetresPerUnit(rig.neutral.units) / 1000.0;
    const FaceMesh& mesh = rig.neutral;
    const bool uvs = options.uvs && mesh.hasUvs();

    // glTF vertices: one per (vertex, uv) pair so per-corner UVs survive.
    std::vector<int> sourceVertex, sourceUv;
    std::vector<std::uint32_t> indices(3 * mesh.numTriangles());
    {
        std::map<std::pair<int, int>, int> index;
        for (int f = 0; f < mesh.numTriangles(); ++f)
            for (int c = 0; c < 3; ++c) {
                const int v = mesh.triangles(f, c), t = uvs ? mesh.uvTriangles(f, c) : -1;
                auto [it, inserted] = index.emplace(std::make_pair(v, t), static_cast<int>(sourceVertex.size()));
                if (inserted) {
                    sourceVertex.push_back(v);
                    sourceUv.push_back(t);
                }
                indices[3 * f + c] = static_cast<std::uint32_t>(it->second);
            }
    }
    const int nv = static_cast<int>(sourceVertex.size());

    tinygltf::Model model;
    model.asset.version = "2.0";
    model.asset.generator = "libwrinkle";
    model.buffers.resize(1);
    std::vector<unsigned char>& data = model.buffers[0].data;
    Builder b{model, data};

    tinygltf::Primitive prim;
    prim.mode = TINYGLTF_MODE_TRIANGLES;
    {
        tinygltf::Accessor a;
        a.bufferView = b.addView(indices.data(), indices.size() * 4, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
        a.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
        a.count = indices.size();
        a.type = TINYGLTF_TYPE_SCALAR;
        model.accessors.push_back(a);
        prim.indices = static_cast<int>(model.accessors.size()) - 1;
    }
    std::vector<float> buf(3 * nv);
    for (int i = 0; i < nv; ++i)
        for (int c = 0; c < 3; ++c) buf[3 * i + c] = static_cast<float>(scale * mesh.vertices(sourceVertex[i], c));
    prim.attributes["POSITION"] = b.addFloats(buf, 3, TINYGLTF_TARGET_ARRAY_BUFFER, true);
    if (options.normals) {
        const Eigen::MatrixX3d N = computeVertexNormals(mesh.vertices, mesh.triangles);
        for (int i = 0; i < nv; ++i)
            for (int c = 0; c < 3; ++c) buf[3 * i + c] = static_cast<float>(N(sourceVertex[i], c));
        prim.attributes["NORMAL"] = b.addFloats(buf, 3, TINYGLTF_TARGET_ARRAY_BUFFER, false);
    }
    if (uvs) {
        std::vector<float> uv(2 * nv);
        for (int i = 0; i < nv; ++i) {
            uv[2 * i] = static_cast<float>(mesh.uvs(sourceUv[i], 0));
            uv[2 * i + 1] = static_cast<float>(1.0 - mesh.uvs(sourceUv[i], 1));  // glTF: v down from the top
        }
        prim.attributes["TEXCOORD_0"] = b.addFloats(uv, 2, TINYGLTF_TARGET_ARRAY_BUFFER, false);
    }
    tinygltf::Value::Array names;
    for (int s = 0; s < rig.numShapes(); ++s) {
        for (int i = 0; i < nv; ++i)
            for (int c = 0; c < 3; ++c) buf[3 * i + c] = static_cast<float>(scale * rig.deltas[s](sourceVertex[i], c));
        prim.targets.push_back({{"POSITION", b.addFloats(buf, 3, TINYGLTF_TARGET_ARRAY_BUFFER, true)}});
        names.emplace_back(rig.names[s]);
    }
    tinygltf::Mesh gm;
    gm.name = "face";
    gm.primitives.push_back(prim);
    gm.weights.assign(rig.numShapes(), 0.0);
    tinygltf::Value::Object extras;
    extras["targetNames"] = tinygltf::Value(names);
    int mapCount = 0;
    if (options.wrinkleMaps && !options.wrinkleMaps->empty()) {
        if (!mesh.hasUvs()) throw InvalidInputError("exportGltf: wrinkle maps need a rig with UVs");
        if (!uvs) throw InvalidInputError("exportGltf: wrinkle maps need the UVs exported (options.uvs)");
        if (options.textureMaxSide < 16) throw InvalidInputError("exportGltf: textureMaxSide must be >= 16");
        tinygltf::Value::Array list;
        for (const WrinkleMap& m : *options.wrinkleMaps) {
            m.validate("exportGltf");
            const int target = rig.find(m.name);
            if (target < 0) throw InvalidInputError("exportGltf: wrinkle map '" + m.name + "' names no rig expression");
            list.push_back(addWrinkleMap(model, b, m, target, mesh, options.textureMaxSide));
            ++mapCount;
        }
        tinygltf::Value::Object wm;
        wm["format"] = tinygltf::Value(std::string("libwrinkle-wrinkle-maps"));
        wm["version"] = tinygltf::Value(1);
        wm["blend"] = tinygltf::Value(std::string("D(t) = sum_i weights[target_i](t) * mask_i * h_i (mm along the normal)"));
        wm["texCoord"] = tinygltf::Value(0);
        wm["maps"] = tinygltf::Value(list);
        extras["wrinkleMaps"] = tinygltf::Value(wm);
        // A plain skin material so viewers that ignore the extras still shade the face.
        tinygltf::Material mat;
        mat.name = "skin";
        mat.pbrMetallicRoughness.baseColorFactor = {0.86, 0.66, 0.55, 1.0};
        mat.pbrMetallicRoughness.metallicFactor = 0.0;
        mat.pbrMetallicRoughness.roughnessFactor = 0.6;
        model.materials.push_back(mat);
        gm.primitives[0].material = 0;
    }
    gm.extras = tinygltf::Value(extras);
    model.meshes.push_back(gm);

    tinygltf::Node node;
    node.name = "head";
    node.mesh = 0;
    const Eigen::Matrix3d flip = Eigen::Vector3d(1, -1, -1).asDiagonal();  // camera (y down, z ahead) -> y-up world
    auto nodeTrs = [&](const Pose& p, Eigen::Vector3d& t, Eigen::Quaterniond& q) {
        t = flip * p.translation();
        q = Eigen::Quaterniond(flip * p.linear());
        q.normalize();
    };
    int frames = 0;
    if (animation) {
        const RigAnimation& an = *animation;
        frames = static_cast<int>(an.times.size());
        std::vector<float> times(frames);
        for (int i = 0; i < frames; ++i) times[i] = static_cast<float>(an.times[i]);
        const int input = b.addFloats(times, 1, 0, true);
        tinygltf::Animation ga;
        ga.name = an.name;
        auto addChannel = [&](int output, const char* pathName) {
            tinygltf::AnimationSampler s;
            s.input = input;
            s.output = output;
            s.interpolation = "LINEAR";
            ga.samplers.push_back(s);
            tinygltf::AnimationChannel ch;
            ch.sampler = static_cast<int>(ga.samplers.size()) - 1;
            ch.target_node = 0;
            ch.target_path = pathName;
            ga.channels.push_back(ch);
        };
        if (rig.numShapes() > 0) {
            std::vector<float> w;
            w.reserve(static_cast<size_t>(frames) * rig.numShapes());
            for (const auto& fw : an.weights)
                for (int s = 0; s < rig.numShapes(); ++s) w.push_back(static_cast<float>(fw[s]));
            addChannel(b.addFloats(w, 1, 0, false), "weights");
        }
        if (!an.headPoses.empty()) {
            std::vector<float> tr, rot;
            Eigen::Quaterniond prev(1, 0, 0, 0);
            for (int i = 0; i < frames; ++i) {
                Eigen::Vector3d t;
                Eigen::Quaterniond q;
                nodeTrs(an.headPoses[i], t, q);
                if (i > 0 && q.dot(prev) < 0) q.coeffs() = -q.coeffs();  // shortest-path interpolation
                prev = q;
                for (int c = 0; c < 3; ++c) tr.push_back(static_cast<float>(t[c]));
                rot.insert(rot.end(), {static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(q.z()),
                                       static_cast<float>(q.w())});
            }
            addChannel(b.addFloats(tr, 3, 0, false), "translation");
            addChannel(b.addFloats(rot, 4, 0, false), "rotation");
            Eigen::Vector3d t;
            Eigen::Quaterniond q;
            nodeTrs(an.headPoses[0], t, q);
            node.translation = {t.x(), t.y(), t.z()};
            node.rotation = {q.x(), q.y(), q.z(), q.w()};
            for (int s = 0; s < rig.numShapes(); ++s) model.meshes[0].weights[s] = an.weights[0][s];
        }
        model.animations.push_back(ga);
    }
    model.nodes.push_back(node);
    tinygltf::Scene scene;
    scene.name = "rig";
    scene.nodes.push_back(0);
    model.scenes.push_back(scene);
    model.defaultScene = 0;

    const bool binary = options.binary || endsWith(path, ".glb") || endsWith(path, ".GLB");
    writeAtomically(path, [&](const std::string& tmp) {
        tinygltf::TinyGLTF writer;
        if (!writer.WriteGltfSceneToFile(&model, tmp, false, true, !binary, binary))
            throw IoError(fileMessage(path, "tinygltf could not write the file"));
        if (!std::filesystem::exists(tmp)) throw IoError(fileMessage(path, "cannot write"));
    });
    GltfExportResult r;
    r.vertices = nv;
    r.targets = rig.numShapes();
    r.frames = frames;
    r.wrinkleMaps = mapCount;
    r.bytes = static_cast<long long>(data.size());
    return r;
}

Rig importGltfRig(const std::string& path) {
    tinygltf::Model model;
    tinygltf::TinyGLTF loader;
    // Textures (e.g. wrinkle maps) are not decoded: the rig needs only the geometry.
    loader.SetImageLoader([](tinygltf::Image*, const int, std::string*, std::string*, int, int, const unsigned char*, int,
                             void*) { return true; },
                          nullptr);
    std::string err, warn;
    const bool ok = endsWith(path, ".glb") || endsWith(path, ".GLB") ? loader.LoadBinaryFromFile(&model, &err, &warn, path)
                                                                      : loader.LoadASCIIFromFile(&model, &err, &warn, path);
    if (!ok) throw IoError(fileMessage(path, "not a readable glTF file: " + err));
    if (model.meshes.empty() || model.meshes[0].primitives.empty())
        throw IoError(fileMessage(path, "the file has no mesh"));
    const tinygltf::Primitive& prim = model.meshes[0].primitives[0];
    auto readFloats = [&](int accessor, int comps) {
        if (accessor < 0 || accessor >= static_cast<int>(model.accessors.size()))
            throw IoError(fileMessage(path, "bad accessor index"));
        const tinygltf::Accessor& a = model.accessors[accessor];
        if (a.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT || tinygltf::GetNumComponentsInType(a.type) != comps)
            throw IoError(fileMessage(path, "unexpected accessor type"));
        const tinygltf::BufferView& v = model.bufferViews.at(a.bufferView);
        const auto& d = model.buffers.at(v.buffer).data;
        const size_t stride = v.byteStride ? v.byteStride : comps * sizeof(float);
        Eigen::MatrixXd out(a.count, comps);
        for (size_t i = 0; i < a.count; ++i) {
            const size_t off = v.byteOffset + a.byteOffset + i * stride;
            if (off + comps * sizeof(float) > d.size()) throw IoError(fileMessage(path, "accessor runs past its buffer"));
            for (int c = 0; c < comps; ++c) {
                float x;
                std::memcpy(&x, d.data() + off + c * sizeof(float), sizeof(float));
                out(i, c) = x;
            }
        }
        return out;
    };
    if (!prim.attributes.count("POSITION")) throw IoError(fileMessage(path, "the mesh has no POSITION"));
    Rig rig;
    rig.neutral.vertices = readFloats(prim.attributes.at("POSITION"), 3);
    rig.neutral.units = "m";
    const tinygltf::Accessor& ia = model.accessors.at(prim.indices);
    const tinygltf::BufferView& iv = model.bufferViews.at(ia.bufferView);
    const auto& id = model.buffers.at(iv.buffer).data;
    rig.neutral.triangles.resize(ia.count / 3, 3);
    for (size_t i = 0; i < 3 * (ia.count / 3); ++i) {
        const size_t off = iv.byteOffset + ia.byteOffset;
        std::uint32_t x = 0;
        if (ia.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
            std::memcpy(&x, id.data() + off + 4 * i, 4);
        else if (ia.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT) {
            std::uint16_t s;
            std::memcpy(&s, id.data() + off + 2 * i, 2);
            x = s;
        } else
            throw IoError(fileMessage(path, "unsupported index type"));
        rig.neutral.triangles(i / 3, i % 3) = static_cast<int>(x);
    }
    const auto& ex = model.meshes[0].extras;
    for (size_t s = 0; s < prim.targets.size(); ++s) {
        if (!prim.targets[s].count("POSITION")) throw IoError(fileMessage(path, "a morph target has no POSITION"));
        rig.deltas.push_back(readFloats(prim.targets[s].at("POSITION"), 3));
        std::string name = "target" + std::to_string(s);
        if (ex.IsObject() && ex.Has("targetNames") && ex.Get("targetNames").IsArray() &&
            s < ex.Get("targetNames").ArrayLen() && ex.Get("targetNames").Get(static_cast<int>(s)).IsString())
            name = ex.Get("targetNames").Get(static_cast<int>(s)).Get<std::string>();
        rig.names.push_back(name);
    }
    rig.validate(path);
    return rig;
}

}  // namespace wrinkle
