// Encoded frames (JPEG, PNG) to 8-bit gray, checked before and while they
// are decoded: the size an image declares is read from its header and must be
// the camera's before a single pixel is allocated, and a JPEG the decoder
// warns about (corrupt or truncated entropy data, which libjpeg would fill
// with grey and only print about) is refused, not mapped.
#pragma once

#include <cstdint>
#include <opencv2/core/mat.hpp>
#include <optional>
#include <span>
#include <string>

namespace microsnap::app {

enum class ImageFormat { Jpeg, Png, Other };

struct ImageHeader {
  ImageFormat format = ImageFormat::Other;
  int width = 0, height = 0;  // as declared; 0 when the header cannot be read
  bool gray = false;          // one 8-bit channel (a JPEG's gray colour space, PNG type 0 depth 8)
};

// The format and declared size, from the first bytes only (JPEG: its SOF
// marker; PNG: IHDR).  Never reads outside `bytes`.
ImageHeader readImageHeader(std::span<const std::uint8_t> bytes);

struct DecodedImage {
  cv::Mat gray;  // 8-bit, the expected size; empty when refused
  enum class Refusal { None, NotAnImage, WrongSize, Corrupt } refusal = Refusal::None;
  std::string why;  // "JPEG declares 30000x30000, the camera is 640x480", "corrupt JPEG data: ..."
};

// Decodes a JPEG or PNG whose header declares `expected` (width x height) to
// 8-bit gray; anything else is refused with the reason.  The declared size is
// checked before decoding, and a JPEG the decoder warns about is refused.
DecodedImage decodeGray(std::span<const std::uint8_t> bytes, cv::Size expected);

}  // namespace microsnap::app
