#include "io/jpeg_codec.hpp"

#include <cstdio>
#include <cstring>
// jpeglib.h needs FILE and size_t declared first
#include <jerror.h>
#include <jpeglib.h>

#include <csetjmp>
#include <memory>

#include "wrinkle/error.hpp"

namespace wrinkle::detail {
namespace {

// libjpeg reports errors through error_exit, which must not return: longjmp back to
// the frame that called setjmp. Everything that owns memory lives outside that frame.
struct JpegError {
    jpeg_error_mgr mgr;
    std::jmp_buf jump;
    char message[JMSG_LENGTH_MAX] = "";
};

void onErrorExit(j_common_ptr c) {
    auto* e = reinterpret_cast<JpegError*>(c->err);
    (*c->err->format_message)(c, e->message);
    std::longjmp(e->jump, 1);
}
void onMessage(j_common_ptr, int) {}  // warnings (e.g. corrupt data in the scan) are not printed

enum class Decoded { ok, failed, unsupported };

Decoded decode(jpeg_decompress_struct& d, JpegError& err, FILE* f, cv::Mat& img) {
    if (setjmp(err.jump)) return Decoded::failed;
    jpeg_create_decompress(&d);
    jpeg_stdio_src(&d, f);
    jpeg_read_header(&d, TRUE);
    if (d.jpeg_color_space == JCS_CMYK || d.jpeg_color_space == JCS_YCCK) return Decoded::unsupported;
    const bool gray = d.num_components == 1;
    d.out_color_space = gray ? JCS_GRAYSCALE : JCS_EXT_BGR;
    jpeg_start_decompress(&d);
    img.create(static_cast<int>(d.output_height), static_cast<int>(d.output_width), gray ? CV_8UC1 : CV_8UC3);
    while (d.output_scanline < d.output_height) {
        JSAMPROW row = img.ptr<JSAMPLE>(static_cast<int>(d.output_scanline));
        jpeg_read_scanlines(&d, &row, 1);
    }
    jpeg_finish_decompress(&d);
    return Decoded::ok;
}

bool encode(jpeg_compress_struct& c, JpegError& err, const cv::Mat& img, int quality, unsigned char** buf,
            unsigned long* size) {
    if (setjmp(err.jump)) return false;
    jpeg_create_compress(&c);
    jpeg_mem_dest(&c, buf, size);
    c.image_width = static_cast<JDIMENSION>(img.cols);
    c.image_height = static_cast<JDIMENSION>(img.rows);
    c.input_components = img.channels();
    c.in_color_space = img.channels() == 1 ? JCS_GRAYSCALE : JCS_EXT_BGR;
    jpeg_set_defaults(&c);
    jpeg_set_quality(&c, quality, TRUE);
    jpeg_start_compress(&c, TRUE);
    while (c.next_scanline < c.image_height) {
        JSAMPROW row = const_cast<JSAMPROW>(img.ptr<JSAMPLE>(static_cast<int>(c.next_scanline)));
        jpeg_write_scanlines(&c, &row, 1);
    }
    jpeg_finish_compress(&c);
    return true;
}

}  // namespace

bool isJpegSignature(const unsigned char* head, size_t n) {
    return n >= 3 && head[0] == 0xFF && head[1] == 0xD8 && head[2] == 0xFF;
}

cv::Mat readJpeg(const std::string& path) {
    std::unique_ptr<FILE, int (*)(FILE*)> f(std::fopen(path.c_str(), "rb"), &std::fclose);
    if (!f) throw IoError(fileMessage(path, std::string("cannot open JPEG: ") + std::strerror(errno)));
    jpeg_decompress_struct d{};
    JpegError err;
    d.err = jpeg_std_error(&err.mgr);
    err.mgr.error_exit = onErrorExit;
    err.mgr.emit_message = onMessage;
    cv::Mat img;
    const Decoded r = decode(d, err, f.get(), img);
    jpeg_destroy_decompress(&d);
    if (r == Decoded::failed)
        throw IoError(fileMessage(path, std::string("cannot decode JPEG (truncated or corrupt): ") + err.message));
    if (r == Decoded::unsupported) return cv::Mat();
    return img;
}

std::vector<unsigned char> encodeJpeg(const cv::Mat& image, int quality, const std::string& what) {
    if (image.empty()) throw InvalidInputError(fileMessage(what, "cannot write an empty image"));
    cv::Mat img = image;
    if (img.depth() != CV_8U) image.convertTo(img, CV_8U);  // as cv::imwrite does
    if (img.channels() == 4) {
        cv::Mat bgr(img.size(), CV_8UC3);
        const int fromTo[] = {0, 0, 1, 1, 2, 2};
        cv::mixChannels(&img, 1, &bgr, 1, fromTo, 3);
        img = bgr;
    }
    if (img.channels() != 1 && img.channels() != 3)
        throw InvalidInputError(fileMessage(what, "cannot write a " + std::to_string(img.channels()) + "-channel image as JPEG"));
    jpeg_compress_struct c{};
    JpegError err;
    c.err = jpeg_std_error(&err.mgr);
    err.mgr.error_exit = onErrorExit;
    err.mgr.emit_message = onMessage;
    unsigned char* buf = nullptr;
    unsigned long size = 0;
    const bool ok = encode(c, err, img, quality, &buf, &size);
    jpeg_destroy_compress(&c);
    std::vector<unsigned char> out;
    if (ok && buf) out.assign(buf, buf + size);
    std::free(buf);
    if (!ok) throw IoError(fileMessage(what, std::string("cannot encode JPEG: ") + err.message));
    return out;
}

}  // namespace wrinkle::detail
