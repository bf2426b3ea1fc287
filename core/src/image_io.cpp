#include "mapalign/image_io.h"

#include <png.h>

#include <algorithm>
#include <cctype>
#include <csetjmp>
#include <cstdio>
#include <cstring>

// After <cstdio>: jpeglib.h uses FILE and size_t without declaring them.
#include <jpeglib.h>

namespace mapalign {
namespace {

[[noreturn]] void Fail(const std::string& path, const std::string& problem) {
  throw Error(Error::Kind::kInput, path + ": " + problem);
}

uint32_t BigEndian32(const std::vector<uint8_t>& b, size_t at) {
  return (uint32_t{b[at]} << 24) | (uint32_t{b[at + 1]} << 16) | (uint32_t{b[at + 2]} << 8) |
         uint32_t{b[at + 3]};
}

bool IsPng(const std::vector<uint8_t>& b) {
  static const uint8_t kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  return b.size() >= 8 && std::equal(kSignature, kSignature + 8, b.begin());
}

// SOI then the first marker's 0xFF.
bool IsJpeg(const std::vector<uint8_t>& b) {
  return b.size() >= 3 && b[0] == 0xFF && b[1] == 0xD8 && b[2] == 0xFF;
}

bool IsPnm(const std::vector<uint8_t>& b) {
  return b.size() >= 2 && b[0] == 'P' && (b[1] == '2' || b[1] == '3' || b[1] == '5' || b[1] == '6');
}

// OpenCV's fixed-point BGR2GRAY, so that RGB(A) inputs give the gray values it would.
uint8_t Gray(uint32_t r, uint32_t g, uint32_t b) {
  return static_cast<uint8_t>((r * 4899 + g * 9617 + b * 1868 + (1 << 13)) >> 14);
}

// The next unsigned number of a PNM header or ASCII body (whitespace and # comments skipped).
uint64_t PnmNumber(const std::string& path, const std::vector<uint8_t>& b, size_t* i) {
  for (;;) {
    while (*i < b.size() && std::isspace(b[*i])) ++*i;
    if (*i < b.size() && b[*i] == '#') {
      while (*i < b.size() && b[*i] != '\n') ++*i;
    } else {
      break;
    }
  }
  if (*i >= b.size() || !std::isdigit(b[*i])) Fail(path, "malformed PNM file (expected a number)");
  uint64_t v = 0;
  for (size_t digits = 0; *i < b.size() && std::isdigit(b[*i]); ++digits) {
    if (digits >= 12) Fail(path, "malformed PNM file (number too large)");
    v = v * 10 + (b[(*i)++] - '0');
  }
  return v;
}

ImageSamples DecodePnm(const std::string& path, const std::vector<uint8_t>& b) {
  const bool ascii = b[1] == '2' || b[1] == '3';
  const int channels = (b[1] == '3' || b[1] == '6') ? 3 : 1;
  size_t i = 2;
  const uint64_t w = PnmNumber(path, b, &i), h = PnmNumber(path, b, &i),
                 maxval = PnmNumber(path, b, &i);
  if (maxval == 0 || maxval > 65535)
    Fail(path, "malformed PNM file (maximum value " + std::to_string(maxval) + ")");
  ImageSamples image;
  image.width = static_cast<int>(w);
  image.height = static_cast<int>(h);
  image.channels = channels;
  const size_t samples = static_cast<size_t>(w * h) * channels;
  const int bytes_per_sample = maxval > 255 ? 2 : 1;
  if (!ascii) {
    ++i;  // the single whitespace after maxval
    if (b.size() < i + samples * bytes_per_sample) Fail(path, "truncated PNM file");
  }
  image.samples.resize(samples);
  for (size_t k = 0; k < samples; ++k) {
    uint64_t v;
    if (ascii) {
      v = PnmNumber(path, b, &i);
    } else if (bytes_per_sample == 2) {
      v = (uint32_t{b[i + 2 * k]} << 8) | b[i + 2 * k + 1];
    } else {
      v = b[i + k];
    }
    if (v > maxval) Fail(path, "PNM sample above the maximum value");
    image.samples[k] = static_cast<uint8_t>((v * 255 + maxval / 2) / maxval);
  }
  return image;
}

ImageSamples DecodePng(const std::string& path, const std::vector<uint8_t>& bytes) {
  png_image image;
  std::memset(&image, 0, sizeof image);
  image.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_memory(&image, bytes.data(), bytes.size())) {
    Fail(path, std::string("cannot decode PNG: ") + image.message);
  }
  // Samples as stored: 16-bit read in libpng's linear format (so that it applies no gamma) and
  // scaled to 8 bits here; palettes are expanded by libpng (a tRNS chunk becomes alpha).
  const bool color = (image.format & PNG_FORMAT_FLAG_COLOR) != 0;
  const bool wide = (image.format & PNG_FORMAT_FLAG_LINEAR) != 0;
  const bool alpha = (image.format & PNG_FORMAT_FLAG_ALPHA) != 0;
  image.format = (color ? PNG_FORMAT_FLAG_COLOR : 0) | (alpha ? PNG_FORMAT_FLAG_ALPHA : 0) |
                 (wide ? PNG_FORMAT_FLAG_LINEAR : 0);
  ImageSamples out;
  out.width = static_cast<int>(image.width);
  out.height = static_cast<int>(image.height);
  out.channels = (color ? 3 : 1) + (alpha ? 1 : 0);
  const size_t count = size_t(image.width) * image.height * out.channels;
  if (!wide) {
    out.samples.resize(count);
    if (!png_image_finish_read(&image, nullptr, out.samples.data(), 0, nullptr)) {
      Fail(path, std::string("cannot decode PNG: ") + image.message);
    }
    return out;
  }
  std::vector<uint16_t> wide_samples(count);
  if (!png_image_finish_read(&image, nullptr, wide_samples.data(), 0, nullptr)) {
    Fail(path, std::string("cannot decode PNG: ") + image.message);
  }
  out.samples.resize(count);
  for (size_t k = 0; k < count; ++k) {
    out.samples[k] = static_cast<uint8_t>((uint32_t{wide_samples[k]} * 255 + 32767) / 65535);
  }
  return out;
}

// libjpeg reports errors by calling error_exit, which must not return: it jumps back to the
// reader. Warnings (corrupt data, a truncated file that libjpeg would pad with gray) are errors
// too: a map that is not what was saved would be aligned wrongly without a word.
struct JpegErrors {
  jpeg_error_mgr manager;
  std::jmp_buf jump;
  char message[JMSG_LENGTH_MAX];
};

void JpegFail(j_common_ptr info) {
  auto* errors = reinterpret_cast<JpegErrors*>(info->err);
  (*info->err->format_message)(info, errors->message);
  std::longjmp(errors->jump, 1);
}

void JpegMessage(j_common_ptr info, int level) {
  if (level < 0) JpegFail(info);  // a warning; trace messages (level >= 0) are ignored
}

// The header, and with `samples` the whole image as 8-bit gray (libjpeg converts color with the
// weights of Gray() above). Between setjmp and the decoder's calls live only objects without
// destructors, as a longjmp over one would be undefined; the samples vector is the caller's.
bool ReadJpeg(const std::vector<uint8_t>& bytes, uint64_t* width, uint64_t* height,
              std::vector<uint8_t>* samples, char (&message)[JMSG_LENGTH_MAX]) {
  jpeg_decompress_struct info;
  JpegErrors errors;
  info.err = jpeg_std_error(&errors.manager);
  errors.manager.error_exit = JpegFail;
  errors.manager.emit_message = JpegMessage;
  errors.message[0] = '\0';
  if (setjmp(errors.jump)) {
    jpeg_destroy_decompress(&info);
    std::memcpy(message, errors.message, sizeof(message));
    return false;
  }
  jpeg_create_decompress(&info);
  jpeg_mem_src(&info, bytes.data(), static_cast<unsigned long>(bytes.size()));
  jpeg_read_header(&info, TRUE);
  *width = info.image_width;
  *height = info.image_height;
  if (samples != nullptr) {
    info.out_color_space = JCS_GRAYSCALE;
    jpeg_start_decompress(&info);
    samples->resize(size_t(info.output_width) * info.output_height);
    while (info.output_scanline < info.output_height) {
      JSAMPROW row = samples->data() + size_t(info.output_scanline) * info.output_width;
      jpeg_read_scanlines(&info, &row, 1);
    }
    jpeg_finish_decompress(&info);
  }
  jpeg_destroy_decompress(&info);
  return true;
}

ImageSamples DecodeJpeg(const std::string& path, const std::vector<uint8_t>& bytes) {
  ImageSamples out;
  uint64_t w = 0, h = 0;
  char message[JMSG_LENGTH_MAX];
  if (!ReadJpeg(bytes, &w, &h, &out.samples, message)) {
    Fail(path, std::string("cannot decode JPEG: ") + message);
  }
  out.width = static_cast<int>(w);
  out.height = static_cast<int>(h);
  out.channels = 1;
  return out;
}

}  // namespace

bool LooksLikeImage(const std::vector<uint8_t>& bytes) {
  return IsPng(bytes) || IsPnm(bytes) || IsJpeg(bytes);
}

void ReadImageHeader(const std::string& path, const std::vector<uint8_t>& b, uint64_t* w,
                     uint64_t* h) {
  if (IsPng(b)) {
    if (b.size() < 24 || b[12] != 'I' || b[13] != 'H' || b[14] != 'D' || b[15] != 'R') {
      Fail(path, "truncated or malformed PNG header (no IHDR chunk)");
    }
    *w = BigEndian32(b, 16);
    *h = BigEndian32(b, 20);
    return;
  }
  if (IsPnm(b)) {
    size_t i = 2;
    *w = PnmNumber(path, b, &i);
    *h = PnmNumber(path, b, &i);
    return;
  }
  if (IsJpeg(b)) {
    char message[JMSG_LENGTH_MAX];
    if (!ReadJpeg(b, w, h, nullptr, message)) {
      Fail(path, std::string("malformed JPEG header: ") + message);
    }
    return;
  }
  Fail(path, "not a PNG, PGM or JPEG image");
}

ImageSamples DecodeImageSamples(const std::string& path, const std::vector<uint8_t>& bytes) {
  if (IsPng(bytes)) return DecodePng(path, bytes);
  if (IsPnm(bytes)) return DecodePnm(path, bytes);
  if (IsJpeg(bytes)) return DecodeJpeg(path, bytes);
  Fail(path, "not a PNG, PGM or JPEG image");
}

MapImage ToGray(ImageSamples image) {
  MapImage map;
  map.width = image.width;
  map.height = image.height;
  if (image.channels == 1) {
    map.pixels = std::move(image.samples);
    return map;
  }
  const bool color = image.channels >= 3;
  const bool alpha = image.channels == 2 || image.channels == 4;
  const size_t n = size_t(image.width) * image.height;
  map.pixels.resize(n);
  for (size_t p = 0; p < n; ++p) {
    const uint8_t* s = image.samples.data() + p * image.channels;
    const uint32_t gray = color ? Gray(s[0], s[1], s[2]) : s[0];
    // Transparent is the paper under a drawing: composite onto white.
    const uint32_t a = alpha ? s[image.channels - 1] : 255;
    map.pixels[p] = static_cast<uint8_t>((gray * a + 255 * (255 - a) + 127) / 255);
  }
  return map;
}

MapImage DecodeImage(const std::string& path, const std::vector<uint8_t>& bytes) {
  return ToGray(DecodeImageSamples(path, bytes));
}

void WritePng(const std::string& path, int width, int height, int channels, const uint8_t* pixels) {
  if (width <= 0 || height <= 0 || (channels != 1 && channels != 3)) {
    Fail(path, "cannot write an image of " + std::to_string(width) + "x" + std::to_string(height) +
                   "x" + std::to_string(channels));
  }
  png_image image;
  std::memset(&image, 0, sizeof image);
  image.version = PNG_IMAGE_VERSION;
  image.width = static_cast<png_uint_32>(width);
  image.height = static_cast<png_uint_32>(height);
  image.format = channels == 1 ? PNG_FORMAT_GRAY : PNG_FORMAT_BGR;
  if (!png_image_write_to_file(&image, path.c_str(), 0, pixels, 0, nullptr)) {
    Fail(path, std::string("cannot write PNG: ") + image.message);
  }
}

}  // namespace mapalign
