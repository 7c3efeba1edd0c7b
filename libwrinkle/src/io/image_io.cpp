#include "wrinkle/io/image_io.hpp"

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>
#include <ImfCompression.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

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

}  // namespace

cv::Mat readColorImage(const std::string& path) {
    requireFile(path, "image file");
    cv::Mat img;
    try {
        img = cv::imread(path, cv::IMREAD_UNCHANGED);
    } catch (const cv::Exception& e) {
        throw IoError(fileMessage(path, std::string("cannot decode image: ") + e.what()));
    }
    if (img.empty()) throw IoError(fileMessage(path, "cannot decode image (truncated, corrupt or not an image)"));
    checkSize(path, img.cols, img.rows);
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
    writeAtomically(path, [&](const std::string& tmp) {
        bool ok = false;
        try {
            ok = cv::imwrite(tmp, image);
        } catch (const cv::Exception& e) {
            throw IoError(fileMessage(path, std::string("cannot write image: ") + e.what()));
        }
        if (!ok) throw IoError(fileMessage(path, "cannot write image (unknown extension or unwritable)"));
    });
}

cv::Mat readDepthPng(const std::string& path, double mmPerUnit) {
    requireFile(path, "depth file");
    cv::Mat raw;
    try {
        raw = cv::imread(path, cv::IMREAD_ANYDEPTH | cv::IMREAD_GRAYSCALE);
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
    ExrImage out;
    try {
        Imf::InputFile file(path.c_str());
        const Imath::Box2i dw = file.header().dataWindow();
        const long long w = static_cast<long long>(dw.max.x) - dw.min.x + 1;
        const long long h = static_cast<long long>(dw.max.y) - dw.min.y + 1;
        if (w <= 0 || h <= 0 || w > kMaxImageSide || h > kMaxImageSide)
            throw InvalidInputError(fileMessage(path, "EXR size " + std::to_string(w) + "x" + std::to_string(h) +
                                                          " is empty or over the limit of " + std::to_string(kMaxImageSide)));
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
