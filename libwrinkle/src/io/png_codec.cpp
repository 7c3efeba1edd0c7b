#include "io/png_codec.hpp"

#include <png.h>

#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <memory>

#include "wrinkle/error.hpp"

namespace wrinkle::detail {
namespace {

// libpng reports errors by longjmp: everything that owns memory lives in this state,
// outside the frames that setjmp/longjmp cross.
struct PngState {
    char message[256] = "";
    cv::Mat* image = nullptr;
    std::vector<png_bytep> rows;
    FILE* file = nullptr;
    std::vector<unsigned char>* out = nullptr;
};

void onError(png_structp png, png_const_charp msg) {
    auto* st = static_cast<PngState*>(png_get_error_ptr(png));
    std::snprintf(st->message, sizeof st->message, "%s", msg ? msg : "libpng error");
    png_longjmp(png, 1);
}
void onWarning(png_structp, png_const_charp) {}

void onWrite(png_structp png, png_bytep data, png_size_t n) {
    auto* st = static_cast<PngState*>(png_get_io_ptr(png));
    st->out->insert(st->out->end(), data, data + n);
}
void onFlush(png_structp) {}

// Returns false with st.message set when libpng fails.
bool decode(png_structp png, png_infop info, PngState& st) {
    if (setjmp(png_jmpbuf(png))) return false;
    png_init_io(png, st.file);
    png_read_info(png, info);
    const png_uint_32 w = png_get_image_width(png, info), h = png_get_image_height(png, info);
    const int bitDepth = png_get_bit_depth(png, info), colorType = png_get_color_type(png, info);
    const bool trns = png_get_valid(png, info, PNG_INFO_tRNS) != 0;
    // channels as OpenCV's PNG decoder chooses them
    int channels = 1;
    if (colorType == PNG_COLOR_TYPE_RGB) channels = 3;
    else if (colorType == PNG_COLOR_TYPE_PALETTE) channels = trns ? 4 : 3;
    else if (colorType == PNG_COLOR_TYPE_GRAY_ALPHA || colorType == PNG_COLOR_TYPE_RGB_ALPHA) channels = 4;
    const int depth = bitDepth == 16 ? CV_16U : CV_8U;
    if (colorType == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
    if (colorType == PNG_COLOR_TYPE_GRAY && bitDepth < 8) png_set_expand_gray_1_2_4_to_8(png);
    if (trns && channels == 4) png_set_tRNS_to_alpha(png);
    else if (trns) png_set_strip_alpha(png);  // tRNS on grey/RGB: OpenCV keeps the colour only
    if (channels == 4 && (colorType == PNG_COLOR_TYPE_GRAY_ALPHA)) png_set_gray_to_rgb(png);
    if (channels >= 3) png_set_bgr(png);
    if (bitDepth == 16) png_set_swap(png);  // little-endian host order
    png_set_interlace_handling(png);
    png_read_update_info(png, info);
    if (png_get_rowbytes(png, info) != static_cast<size_t>(w) * channels * (bitDepth == 16 ? 2 : 1)) {
        std::snprintf(st.message, sizeof st.message, "unexpected PNG row layout");
        return false;
    }
    st.image->create(static_cast<int>(h), static_cast<int>(w), CV_MAKETYPE(depth, channels));
    st.rows.resize(h);
    for (png_uint_32 y = 0; y < h; ++y) st.rows[y] = st.image->ptr<png_byte>(static_cast<int>(y));
    png_read_image(png, st.rows.data());
    png_read_end(png, nullptr);
    return true;
}

bool encode(png_structp png, png_infop info, PngState& st, const cv::Mat& img, int level, bool rle) {
    if (setjmp(png_jmpbuf(png))) return false;
    png_set_write_fn(png, &st, onWrite, onFlush);
    png_set_compression_level(png, level);
    if (rle) png_set_compression_strategy(png, 3 /* Z_RLE */);
    const int ch = img.channels();
    const int colorType = ch == 1 ? PNG_COLOR_TYPE_GRAY : ch == 3 ? PNG_COLOR_TYPE_RGB : PNG_COLOR_TYPE_RGB_ALPHA;
    png_set_IHDR(png, info, static_cast<png_uint_32>(img.cols), static_cast<png_uint_32>(img.rows),
                 img.depth() == CV_16U ? 16 : 8, colorType, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
                 PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    if (ch >= 3) png_set_bgr(png);
    if (img.depth() == CV_16U) png_set_swap(png);
    for (int y = 0; y < img.rows; ++y) png_write_row(png, const_cast<png_bytep>(img.ptr<png_byte>(y)));
    png_write_end(png, info);
    return true;
}

}  // namespace

bool isPngSignature(const unsigned char* head, size_t n) {
    return n >= 8 && png_sig_cmp(head, 0, 8) == 0;
}

cv::Mat readPng(const std::string& path) {
    std::unique_ptr<FILE, int (*)(FILE*)> f(std::fopen(path.c_str(), "rb"), &std::fclose);
    if (!f) throw IoError(fileMessage(path, std::string("cannot open PNG: ") + std::strerror(errno)));
    PngState st;
    cv::Mat img;
    st.image = &img;
    st.file = f.get();
    png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &st, onError, onWarning);
    png_infop info = png ? png_create_info_struct(png) : nullptr;
    if (!info) {
        png_destroy_read_struct(&png, nullptr, nullptr);
        throw IoError(fileMessage(path, "cannot decode PNG (out of memory)"));
    }
    const bool ok = decode(png, info, st);
    png_destroy_read_struct(&png, &info, nullptr);
    if (!ok) throw IoError(fileMessage(path, std::string("cannot decode PNG (truncated or corrupt): ") + st.message));
    return img;
}

std::vector<unsigned char> encodePng(const cv::Mat& image, int level, bool rle, const std::string& what) {
    if (image.empty()) throw InvalidInputError(fileMessage(what, "cannot write an empty image"));
    const int ch = image.channels();
    if (ch != 1 && ch != 3 && ch != 4)
        throw InvalidInputError(fileMessage(what, "cannot write a " + std::to_string(ch) + "-channel image as PNG"));
    cv::Mat img = image;
    if (img.depth() != CV_8U && img.depth() != CV_16U) image.convertTo(img, CV_8U);  // as cv::imwrite does
    std::vector<unsigned char> out;
    PngState st;
    st.out = &out;
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &st, onError, onWarning);
    png_infop info = png ? png_create_info_struct(png) : nullptr;
    if (!info) {
        png_destroy_write_struct(&png, nullptr);
        throw IoError(fileMessage(what, "cannot encode PNG (out of memory)"));
    }
    const bool ok = encode(png, info, st, img, level, rle);
    png_destroy_write_struct(&png, &info);
    if (!ok) throw IoError(fileMessage(what, std::string("cannot encode PNG: ") + st.message));
    return out;
}

}  // namespace wrinkle::detail
