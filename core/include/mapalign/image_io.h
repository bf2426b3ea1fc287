// Image files: PNG through libpng, JPEG through libjpeg and PGM/PPM, converted to the 8-bit gray of
// MapImage. OpenCV's imgcodecs would do the same but pulls in ~140 shared libraries (GDAL and
// friends) that cost ~0.2 s at every process start, more than aligning a pair of home maps.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "mapalign/core.h"

namespace mapalign {

// True when the bytes start like a PNG (signature), a PNM (P2/P3/P5/P6) or a JPEG (SOI).
bool LooksLikeImage(const std::vector<uint8_t>& bytes);

// Width and height declared by a PNG (IHDR), PNM (P2/P3/P5/P6) or JPEG (SOF) header, read
// without decoding. Throws Error(kInput) naming `path` when the bytes are none of them.
void ReadImageHeader(const std::string& path, const std::vector<uint8_t>& bytes, uint64_t* width,
                     uint64_t* height);

// The samples of a PNG or PNM as stored, 8 bits each (16-bit scaled, palettes expanded):
// `channels` 1 gray, 2 gray + alpha, 3 RGB, 4 RGBA, interleaved, rows from the top. A JPEG
// (baseline or progressive, gray or color) is decoded to gray; corrupt or truncated data is an
// error, not a padded image.
struct ImageSamples {
  int width = 0;
  int height = 0;
  int channels = 1;
  std::vector<uint8_t> samples;
};
ImageSamples DecodeImageSamples(const std::string& path, const std::vector<uint8_t>& bytes);

// To 8-bit gray: color as OpenCV's BGR2GRAY computes it (fixed point, 0.299 R + 0.587 G +
// 0.114 B), then alpha composited onto white (a transparent pixel of a drawing is paper).
MapImage ToGray(ImageSamples image);

// DecodeImageSamples then ToGray. Throws Error(kInput) naming `path` and the problem.
MapImage DecodeImage(const std::string& path, const std::vector<uint8_t>& bytes);

// Writes an 8-bit PNG; `channels` is 1 (gray) or 3 (in B, G, R order, as OpenCV stores color).
// Throws Error(kInput) naming `path` when it cannot be written.
void WritePng(const std::string& path, int width, int height, int channels, const uint8_t* pixels);

}  // namespace mapalign
