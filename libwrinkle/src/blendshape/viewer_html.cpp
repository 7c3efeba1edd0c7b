// The self-contained animation viewer page (three.js + glTF + textures inline).
#include "wrinkle/blendshape/viewer_html.hpp"

#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "detail/fs_query.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/io/atomic_file.hpp"

namespace wrinkle {

namespace {

const char* const kTemplate =
#include "viewer_template.inc"
    ;

std::string readText(const std::string& path, const char* what) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw IoError(fileMessage(path, std::string("cannot read ") + what));
    std::ostringstream s;
    s << in.rdbuf();
    if (in.bad()) throw IoError(fileMessage(path, std::string("read failed: ") + what));
    return s.str();
}

void replaceOnce(std::string& s, const std::string& key, const std::string& value) {
    const size_t p = s.find(key);
    if (p != std::string::npos) s.replace(p, key.size(), value);
}

const char kB64[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

std::string base64(const unsigned char* d, size_t n) {
    std::string out;
    out.reserve((n + 2) / 3 * 4);
    for (size_t i = 0; i < n; i += 3) {
        const unsigned v = (unsigned(d[i]) << 16) | (i + 1 < n ? unsigned(d[i + 1]) << 8 : 0u) | (i + 2 < n ? d[i + 2] : 0u);
        out += kB64[(v >> 18) & 63];
        out += kB64[(v >> 12) & 63];
        out += i + 1 < n ? kB64[(v >> 6) & 63] : '=';
        out += i + 2 < n ? kB64[v & 63] : '=';
    }
    return out;
}

std::vector<unsigned char> unbase64(const std::string& s, size_t from) {
    int table[256];
    for (int& t : table) t = -1;
    for (int i = 0; i < 64; ++i) table[static_cast<unsigned char>(kB64[i])] = i;
    std::vector<unsigned char> out;
    out.reserve((s.size() - from) / 4 * 3);
    unsigned v = 0;
    int bits = 0;
    for (size_t i = from; i < s.size(); ++i) {
        const int t = table[static_cast<unsigned char>(s[i])];
        if (t < 0) continue;  // '=' and line breaks
        v = (v << 6) | unsigned(t);
        bits += 6;
        if (bits >= 8) {
            bits -= 8;
            out.push_back(static_cast<unsigned char>((v >> bits) & 255));
        }
    }
    return out;
}

std::string htmlEscape(const std::string& s) {
    std::string o;
    for (char c : s) {
        if (c == '<') o += "&lt;";
        else if (c == '>') o += "&gt;";
        else if (c == '&') o += "&amp;";
        else o += c;
    }
    return o;
}

}  // namespace

std::string findThreeJs() {
    if (const char* env = std::getenv("WRINKLE_THREEJS"); env && *env) return detail::pathExists(env) ? env : "";
    for (const char* p : {WRINKLE_THREEJS_BUILD_FILE, WRINKLE_THREEJS_INSTALL_FILE})
        if (*p && detail::pathExists(p)) return p;
    return "";
}

void writeViewerHtml(const std::string& path, const std::string& gltfPath, const ViewerOptions& o) {
    const std::string threePath = o.threeJs.empty() ? findThreeJs() : o.threeJs;
    if (threePath.empty())
        throw IoError(fileMessage(path, "three.js not found (set WRINKLE_THREEJS or configure with npm available)"));
    const std::string three = readText(threePath, "three.js");
    std::string text = readText(gltfPath, "glTF file");
    nlohmann::json g = nlohmann::json::parse(text, nullptr, false);
    if (g.is_discarded() || !g.is_object()) throw InvalidInputError(fileMessage(gltfPath, "not a JSON glTF file"));
    if (!g.contains("buffers") || !g["buffers"].is_array() || g["buffers"].empty() || !g["buffers"][0].contains("uri") ||
        !g["buffers"][0]["uri"].is_string() || g["buffers"][0]["uri"].get<std::string>().rfind("data:", 0) != 0)
        throw InvalidInputError(fileMessage(gltfPath, "the viewer needs a .gltf whose buffer is embedded (data: URI)"));
    // Images (wrinkle map textures) become <img> elements, decoded before the page's load event.
    std::string images;
    if (g.contains("images") && g["images"].is_array() && !g["images"].empty()) {
        const std::string& uri = g["buffers"][0]["uri"].get_ref<const std::string&>();
        const std::vector<unsigned char> bin = unbase64(uri, uri.find(',') + 1);
        for (size_t i = 0; i < g["images"].size(); ++i) {
            const auto& im = g["images"][i];
            if (!im.contains("bufferView")) throw InvalidInputError(fileMessage(gltfPath, "image " + std::to_string(i) + " is not in the buffer"));
            const auto& v = g["bufferViews"].at(im["bufferView"].get<size_t>());
            const size_t off = v.value("byteOffset", size_t(0)), len = v.at("byteLength").get<size_t>();
            if (off + len > bin.size()) throw InvalidInputError(fileMessage(gltfPath, "image " + std::to_string(i) + " runs past the buffer"));
            images += "<img id=\"img" + std::to_string(i) + "\" style=\"display:none\" alt=\"\" src=\"data:" +
                      im.value("mimeType", std::string("image/png")) + ";base64," + base64(bin.data() + off, len) + "\">\n";
        }
    }
    // "</" cannot appear inside a <script> element; "<\/" is the same JSON string.
    for (size_t p = 0; (p = text.find("</", p)) != std::string::npos; p += 3) text.replace(p, 2, "<\\/");
    std::string page = kTemplate;
    replaceOnce(page, "@TITLE@", htmlEscape(o.title));
    replaceOnce(page, "@IMAGES@", images);
    replaceOnce(page, "@GLTF@", text);
    replaceOnce(page, "/*@THREEJS@*/", three);
    writeAtomically(path, [&](const std::string& tmp) {
        std::ofstream out(tmp, std::ios::binary);
        out << page;
        out.close();
        if (!out) throw IoError(fileMessage(path, "write failed (disk full?)"));
    });
}

}  // namespace wrinkle
