#include "wrinkle/io/image_io.hpp"

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>
#include <ImfCompression.h>
#include <ImfStringAttribute.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>  // the IMREAD_* flags only: libwrinkle does not link imgcodecs
#include <opencv2/imgproc.hpp>

#include "io/codec_plugin.hpp"
#include "io/jpeg_codec.hpp"
#include "io/png_codec.hpp"
#include "wrinkle/error.hpp"
#include "wrinkle/io/atomic_file.hpp"

namespace wrinkle {
namespace {

void requireFile(const std::string& path, const char* what) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) throw IoError(fileMessage(path, std::string(what) + " not found"));
}

void checkSize(const std::string& path, int w, int h) {
    if (w <= 0 || h <= 0) throw InvalidInputError(fileMessage(path, "image is empty"));
    if (w > kMaxImageSide || h > kMaxImageSide)
        throw InvalidInputError(fileMessage(path, "image is " + std::to_string(w) + "x" + std::to_string(h) +
                                                      ", larger than the limit of " + std::to_string(kMaxImageSide) + " per side"));
}

/// What the container of a PNG or JPEG says before any decoding: the size its
/// header claims (so that an image over the limit is refused instead of
/// allocated) and whether the file is cut short (so that a truncated file is one
/// clear error rather than a decoder library's message). Other formats pass.
struct ImageHeader {
    bool known = false, sized = false;
    long long width = 0, height = 0;
    std::string problem;  ///< non-empty: the file is truncated or malformed
};

ImageHeader inspectImage(const std::string& path) {
    ImageHeader r;
    std::ifstream in(path, std::ios::binary);
    in.seekg(0, std::ios::end);
    const long long size = static_cast<long long>(in.tellg());
    in.seekg(0);
    unsigned char b[8] = {};
    if (size < 8 || !in.read(reinterpret_cast<char*>(b), 8)) return r;
    auto be32 = [](const unsigned char* p) {
        return (static_cast<long long>(p[0]) << 24) | (p[1] << 16) | (p[2] << 8) | p[3];
    };
    static const unsigned char png[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    if (std::equal(png, png + 8, b)) {
        r.known = true;
        long long pos = 8;
        bool first = true;
        for (;;) {
            unsigned char c[8];
            in.seekg(pos);
            if (pos + 12 > size || !in.read(reinterpret_cast<char*>(c), 8)) {
                r.problem = "truncated PNG (no IEND chunk)";
                return r;
            }
            const long long len = be32(c);
            const std::string type(reinterpret_cast<const char*>(c + 4), 4);
            if (first) {
                if (type != "IHDR" || len != 13) {
                    r.problem = "corrupt PNG (no IHDR chunk first)";
                    return r;
                }
                unsigned char wh[8];
                if (!in.read(reinterpret_cast<char*>(wh), 8)) {
                    r.problem = "truncated PNG header";
                    return r;
                }
                r.width = be32(wh);
                r.height = be32(wh + 4);
                r.sized = true;
                first = false;
            }
            if (pos + 12 + len > size) {
                r.problem = "truncated PNG (chunk '" + type + "' runs past the end of the file)";
                return r;
            }
            if (type == "IEND") return r;
            pos += 12 + len;
        }
    }
    if (b[0] != 0xFF || b[1] != 0xD8) return r;  // JPEG: the markers up to the first scan
    r.known = true;
    in.seekg(2);
    bool sof = false;
    for (int guard = 0; guard < 100000; ++guard) {
        int c = in.get();
        if (c != 0xFF) {
            r.problem = c == EOF ? "truncated JPEG (no image data)" : "corrupt JPEG (marker expected)";
            return r;
        }
        while (c == 0xFF) c = in.get();
        if (c == EOF) {
            r.problem = "truncated JPEG (no image data)";
            return r;
        }
        if (c == 0x01 || (c >= 0xD0 && c <= 0xD7)) continue;  // no length
        if (c == 0xD8 || c == 0xD9) {
            r.problem = "corrupt JPEG (image ends before its data)";
            return r;
        }
        unsigned char len[2];
        if (!in.read(reinterpret_cast<char*>(len), 2)) {
            r.problem = "truncated JPEG header";
            return r;
        }
        const int n = (len[0] << 8) | len[1];
        if (n < 2) {
            r.problem = "corrupt JPEG (bad segment length)";
            return r;
        }
        if (c >= 0xC0 && c <= 0xCF && c != 0xC4 && c != 0xC8 && c != 0xCC) {
            unsigned char f[5];
            if (!in.read(reinterpret_cast<char*>(f), 5)) {
                r.problem = "truncated JPEG header";
                return r;
            }
            r.height = (f[1] << 8) | f[2];
            r.width = (f[3] << 8) | f[4];
            r.sized = sof = true;
            in.seekg(n - 7, std::ios::cur);
            continue;
        }
        if (c == 0xDA) {  // start of scan: the header is complete; the file must end with EOI
            if (!sof) {
                r.problem = "corrupt JPEG (scan before the frame header)";
                return r;
            }
            // (some cameras append data after it, so look for it anywhere after the scan header)
            bool eoi = false;
            for (int prev = 0, ch = in.get(); ch != EOF && !eoi; prev = ch, ch = in.get()) eoi = prev == 0xFF && ch == 0xD9;
            if (!eoi) r.problem = "truncated JPEG (no end-of-image marker)";
            return r;
        }
        in.seekg(n - 2, std::ios::cur);
    }
    r.problem = "corrupt JPEG (too many segments)";
    return r;
}

void checkHeaderSize(const std::string& path) {
    const ImageHeader h = inspectImage(path);
    if (!h.known) return;
    if (h.sized && (h.width <= 0 || h.height <= 0))
        throw InvalidInputError(fileMessage(path, "image header says " + std::to_string(h.width) + "x" +
                                                      std::to_string(h.height) + " (empty image)"));
    if (h.width > kMaxImageSide || h.height > kMaxImageSide)
        throw InvalidInputError(fileMessage(path, "image header says " + std::to_string(h.width) + "x" +
                                                      std::to_string(h.height) + ", larger than the limit of " +
                                                      std::to_string(kMaxImageSide) + " per side (not decoded)"));
    if (!h.problem.empty()) throw IoError(fileMessage(path, h.problem));
}

/// Walks an EXR file's (first) header: every attribute's declared size must fit in
/// the file. OpenEXR itself allocates what an attribute claims (up to 2 GB for a
/// 400-byte file, found by fuzz_exr) before it notices the end of the file.
void checkExrHeader(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    in.seekg(0, std::ios::end);
    const long long size = static_cast<long long>(in.tellg());
    in.seekg(0);
    unsigned char magic[8];
    if (size < 8 || !in.read(reinterpret_cast<char*>(magic), 8) || magic[0] != 0x76 || magic[1] != 0x2f ||
        magic[2] != 0x31 || magic[3] != 0x01)
        return;  // not an EXR: OpenEXR says so
    for (int attr = 0; attr < 10000; ++attr) {
        std::string name, type;
        for (int c = in.get(); c != 0; c = in.get()) {
            if (c == EOF || name.size() > 255) throw IoError(fileMessage(path, "truncated or corrupt EXR header"));
            name.push_back(static_cast<char>(c));
        }
        if (name.empty()) return;  // end of the header
        for (int c = in.get(); c != 0; c = in.get()) {
            if (c == EOF || type.size() > 255) throw IoError(fileMessage(path, "truncated or corrupt EXR header"));
            type.push_back(static_cast<char>(c));
        }
        unsigned char b[4];
        if (!in.read(reinterpret_cast<char*>(b), 4)) throw IoError(fileMessage(path, "truncated EXR header"));
        const long long n = static_cast<long long>(static_cast<int32_t>(
            static_cast<uint32_t>(b[0]) | (static_cast<uint32_t>(b[1]) << 8) | (static_cast<uint32_t>(b[2]) << 16) |
            (static_cast<uint32_t>(b[3]) << 24)));
        const long long pos = static_cast<long long>(in.tellg());
        for (char& ch : name)
            if (static_cast<unsigned char>(ch) < 32 || static_cast<unsigned char>(ch) > 126) ch = '?';
        if (n < 0 || pos + n > size)
            throw IoError(fileMessage(path, "corrupt EXR header: attribute '" + name + "' claims " + std::to_string(n) +
                                                " bytes, the file has " + std::to_string(size - pos) + " left"));
        if (type == "chlist") {
            // OpenEXR reads channel entries up to an empty name, whatever the size says;
            // follow it so that the next attributes are checked where OpenEXR reads them
            for (int ch = 0; ch < 10000; ++ch) {
                std::string cn;
                for (int c = in.get(); c != 0; c = in.get()) {
                    if (c == EOF || cn.size() > 255) throw IoError(fileMessage(path, "truncated or corrupt EXR channel list"));
                    cn.push_back(static_cast<char>(c));
                }
                if (cn.empty()) break;
                in.seekg(16, std::ios::cur);  // pixel type, pLinear, reserved, x/y sampling
                if (!in || static_cast<long long>(in.tellg()) > size)
                    throw IoError(fileMessage(path, "truncated or corrupt EXR channel list"));
            }
            continue;
        }
        in.seekg(n, std::ios::cur);
    }
    throw IoError(fileMessage(path, "corrupt EXR header (too many attributes)"));
}

/// The file's extension, lower case, without the dot ("" when none).
std::string extensionOf(const std::string& path) {
    std::string e = std::filesystem::path(path).extension().string();
    if (!e.empty()) e.erase(0, 1);
    for (char& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return e;
}

std::string formatName(const std::string& path) {
    const std::string e = extensionOf(path);
    return e.empty() ? std::string("extension-less") : "." + e;
}

/// Decodes by content: PNG and JPEG here (libpng, libjpeg), anything else through the
/// codec plugin with OpenCV's `cvFlags`. `gray`: colour PNG/JPEG pixels become grey,
/// keeping the depth (what IMREAD_ANYDEPTH | IMREAD_GRAYSCALE does). Empty when the
/// plugin's OpenCV cannot decode the file.
cv::Mat decodeImage(const std::string& path, int cvFlags, bool gray) {
    unsigned char head[8] = {};
    size_t n = 0;
    {
        std::ifstream in(path, std::ios::binary);
        in.read(reinterpret_cast<char*>(head), sizeof head);
        n = static_cast<size_t>(in.gcount());
    }
    cv::Mat img;
    if (detail::isPngSignature(head, n)) img = detail::readPng(path);
    else if (detail::isJpegSignature(head, n)) img = detail::readJpeg(path);  // empty: CMYK, left to OpenCV
    if (img.empty()) return detail::pluginRead(path, cvFlags, formatName(path));
    if (gray && img.channels() == 3) cv::cvtColor(img, img, cv::COLOR_BGR2GRAY);
    else if (gray && img.channels() == 4) cv::cvtColor(img, img, cv::COLOR_BGRA2GRAY);
    return img;
}

void writeBytes(const std::string& tmp, const std::string& path, const std::vector<unsigned char>& bytes) {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) throw IoError(fileMessage(path, "cannot write image (no space left or unwritable folder)"));
}

}  // namespace

cv::Mat readImageUnchanged(const std::string& path) {
    requireFile(path, "image file");
    checkHeaderSize(path);
    cv::Mat img;
    try {
        img = decodeImage(path, cv::IMREAD_UNCHANGED, false);
    } catch (const cv::Exception& e) {
        throw IoError(fileMessage(path, std::string("cannot decode image: ") + e.what()));
    }
    if (img.empty()) throw IoError(fileMessage(path, "cannot decode image (truncated, corrupt or not an image)"));
    checkSize(path, img.cols, img.rows);
    return img;
}

cv::Mat readGrayImage(const std::string& path) {
    cv::Mat img = readImageUnchanged(path);
    if (img.depth() == CV_16U) img.convertTo(img, CV_8U, 1.0 / 257.0);
    else if (img.depth() == CV_32F || img.depth() == CV_64F) img.convertTo(img, CV_8U, 255.0);
    else if (img.depth() != CV_8U) throw InvalidInputError(fileMessage(path, "unsupported pixel type (expected 8- or 16-bit)"));
    if (img.channels() == 3) cv::cvtColor(img, img, cv::COLOR_BGR2GRAY);
    else if (img.channels() == 4) cv::cvtColor(img, img, cv::COLOR_BGRA2GRAY);
    else if (img.channels() == 2) {
        cv::Mat ch[2];
        cv::split(img, ch);
        img = ch[0];
    } else if (img.channels() != 1) {
        throw InvalidInputError(fileMessage(path, "unsupported channel count " + std::to_string(img.channels())));
    }
    return img;
}

cv::Mat readColorImage(const std::string& path) {
    cv::Mat img = readImageUnchanged(path);
    if (img.depth() == CV_16U) {
        img.convertTo(img, CV_8U, 1.0 / 257.0);
    } else if (img.depth() == CV_32F || img.depth() == CV_64F) {
        img.convertTo(img, CV_8U, 255.0);
    } else if (img.depth() != CV_8U) {
        throw InvalidInputError(fileMessage(path, "unsupported pixel type (expected 8- or 16-bit)"));
    }
    if (img.channels() == 1) cv::cvtColor(img, img, cv::COLOR_GRAY2BGR);
    else if (img.channels() == 4) cv::cvtColor(img, img, cv::COLOR_BGRA2BGR);
    else if (img.channels() != 3) throw InvalidInputError(fileMessage(path, "unsupported channel count " + std::to_string(img.channels())));
    return img;
}

void writeImage(const std::string& path, const cv::Mat& image) {
    if (image.empty()) throw InvalidInputError(fileMessage(path, "cannot write an empty image"));
    const std::string ext = extensionOf(path);
    writeAtomically(path, [&](const std::string& tmp) {
        // OpenCV's imwrite defaults: PNG at zlib level 1 with the RLE strategy, JPEG at quality 95
        try {
            if (ext == "png") writeBytes(tmp, path, detail::encodePng(image, 1, true, path));
            else if (ext == "jpg" || ext == "jpeg" || ext == "jpe") writeBytes(tmp, path, detail::encodeJpeg(image, 95, path));
            else detail::pluginWrite(tmp, image, path, formatName(path));
        } catch (const cv::Exception& e) {
            throw IoError(fileMessage(path, std::string("cannot write image: ") + e.what()));
        }
    });
}

cv::Mat readDepthPng(const std::string& path, double mmPerUnit) {
    requireFile(path, "depth file");
    checkHeaderSize(path);
    cv::Mat raw;
    try {
        raw = decodeImage(path, cv::IMREAD_ANYDEPTH | cv::IMREAD_GRAYSCALE, true);
    } catch (const cv::Exception& e) {
        throw IoError(fileMessage(path, std::string("cannot decode depth image: ") + e.what()));
    }
    if (raw.empty()) throw IoError(fileMessage(path, "cannot decode depth image (truncated or corrupt)"));
    checkSize(path, raw.cols, raw.rows);
    if (raw.depth() != CV_16U) throw InvalidInputError(fileMessage(path, "depth image must be 16-bit single-channel"));
    cv::Mat depth;
    raw.convertTo(depth, CV_32F, mmPerUnit / 1000.0);
    return depth;
}

void writeDepthPng(const std::string& path, const cv::Mat& depthMetres, double mmPerUnit) {
    if (depthMetres.empty() || depthMetres.type() != CV_32F)
        throw InvalidInputError(fileMessage(path, "depth must be a non-empty CV_32F image in metres"));
    cv::Mat units(depthMetres.size(), CV_16U);
    for (int y = 0; y < depthMetres.rows; ++y)
        for (int x = 0; x < depthMetres.cols; ++x) {
            const float z = depthMetres.at<float>(y, x);
            const double u = std::isfinite(z) && z > 0 ? std::round(z * 1000.0 / mmPerUnit) : 0.0;
            units.at<uint16_t>(y, x) = static_cast<uint16_t>(std::min(u, 65535.0));
        }
    writeImage(path, units);
}

bool ExrImage::has(const std::string& name) const {
    return std::find(names.begin(), names.end(), name) != names.end();
}

const cv::Mat& ExrImage::channel(const std::string& name) const {
    for (size_t i = 0; i < names.size(); ++i)
        if (names[i] == name) return channels[i];
    throw InvalidInputError("image has no channel '" + name + "'");
}

void ExrImage::add(const std::string& name, const cv::Mat& plane) {
    if (plane.type() != CV_32F) throw InvalidInputError("channel '" + name + "' must be CV_32F");
    if (!channels.empty() && plane.size() != channels.front().size())
        throw InvalidInputError("channel '" + name + "' size differs from the other channels");
    for (size_t i = 0; i < names.size(); ++i)
        if (names[i] == name) {
            channels[i] = plane;
            return;
        }
    names.push_back(name);
    channels.push_back(plane);
}

ExrImage readExr(const std::string& path) {
    requireFile(path, "EXR file");
    checkExrHeader(path);
    ExrImage out;
    try {
        Imf::InputFile file(path.c_str());
        const Imath::Box2i dw = file.header().dataWindow();
        const long long w = static_cast<long long>(dw.max.x) - dw.min.x + 1;
        const long long h = static_cast<long long>(dw.max.y) - dw.min.y + 1;
        if (w <= 0 || h <= 0 || w > kMaxImageSide || h > kMaxImageSide)
            throw InvalidInputError(fileMessage(path, "EXR size " + std::to_string(w) + "x" + std::to_string(h) +
                                                          " is empty or over the limit of " + std::to_string(kMaxImageSide)));
        // A header can claim far more pixels than the file holds: refuse before allocating.
        // Lossless EXR compression stays below ~1100:1 (ZIP/deflate's bound is 1032:1).
        long long channels = 0;
        for (auto it = file.header().channels().begin(); it != file.header().channels().end(); ++it) ++channels;
        std::error_code ec;
        const long long fileBytes = static_cast<long long>(std::filesystem::file_size(path, ec));
        const long long claimed = w * h * 4 * channels;
        if (channels > 64 || (!ec && claimed > 1100 * fileBytes + (1 << 20)))
            throw IoError(fileMessage(path, "EXR header claims " + std::to_string(w) + "x" + std::to_string(h) + " with " +
                                                std::to_string(channels) + " channels but the file has " +
                                                std::to_string(fileBytes) + " bytes (truncated or corrupt)"));
        Imf::FrameBuffer fb;
        for (auto it = file.header().channels().begin(); it != file.header().channels().end(); ++it) {
            if (it.channel().xSampling != 1 || it.channel().ySampling != 1)
                throw InvalidInputError(fileMessage(path, std::string("channel '") + it.name() + "' is subsampled"));
            cv::Mat plane(static_cast<int>(h), static_cast<int>(w), CV_32F, cv::Scalar(0));
            char* base = reinterpret_cast<char*>(plane.ptr<float>()) -
                         (static_cast<long long>(dw.min.x) + static_cast<long long>(dw.min.y) * w) * sizeof(float);
            fb.insert(it.name(), Imf::Slice(Imf::FLOAT, base, sizeof(float), sizeof(float) * w));
            out.names.push_back(it.name());
            out.channels.push_back(plane);
        }
        if (out.names.empty()) throw InvalidInputError(fileMessage(path, "EXR has no channels"));
        for (auto it = file.header().begin(); it != file.header().end(); ++it)
            if (const auto* a = dynamic_cast<const Imf::StringAttribute*>(&it.attribute()))
                out.attributes[it.name()] = a->value();
        file.setFrameBuffer(fb);
        file.readPixels(dw.min.y, dw.max.y);
    } catch (const Error&) {
        throw;
    } catch (const std::exception& e) {
        throw IoError(fileMessage(path, std::string("cannot read EXR: ") + e.what()));
    }
    return out;
}

ExrImage readExr(const std::string& path, const std::vector<std::string>& required) {
    ExrImage img = readExr(path);
    for (const auto& r : required)
        if (!img.has(r)) throw InvalidInputError(fileMessage(path, "EXR has no channel '" + r + "'"));
    return img;
}

void writeExr(const std::string& path, const ExrImage& image) {
    if (image.channels.empty()) throw InvalidInputError(fileMessage(path, "no channels to write"));
    const int w = image.width(), h = image.height();
    for (const auto& c : image.channels)
        if (c.type() != CV_32F || c.cols != w || c.rows != h)
            throw InvalidInputError(fileMessage(path, "channels must be CV_32F of one size"));
    writeAtomically(path, [&](const std::string& tmp) {
        try {
            Imf::Header header(w, h);
            header.compression() = Imf::ZIP_COMPRESSION;
            for (const auto& [name, value] : image.attributes) header.insert(name, Imf::StringAttribute(value));
            std::vector<cv::Mat> contiguous;
            for (size_t i = 0; i < image.names.size(); ++i) {
                header.channels().insert(image.names[i], Imf::Channel(Imf::FLOAT));
                contiguous.push_back(image.channels[i].isContinuous() ? image.channels[i] : image.channels[i].clone());
            }
            Imf::FrameBuffer fb;
            for (size_t i = 0; i < image.names.size(); ++i)
                fb.insert(image.names[i], Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(contiguous[i].ptr<float>()),
                                                     sizeof(float), sizeof(float) * w));
            Imf::OutputFile file(tmp.c_str(), header);
            file.setFrameBuffer(fb);
            file.writePixels(h);
        } catch (const Error&) {
            throw;
        } catch (const std::exception& e) {
            throw IoError(fileMessage(path, std::string("cannot write EXR: ") + e.what()));
        }
    });
}

}  // namespace wrinkle
