#include "app/pipeline/image_decode.h"

#include <turbojpeg.h>

#include <algorithm>
#include <limits>
#include <memory>
#include <opencv2/imgcodecs.hpp>

namespace microsnap::app {

namespace {

constexpr std::uint8_t kPngSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};

std::uint32_t bigEndian32(const std::uint8_t* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) |
         std::uint32_t{p[3]};
}

bool startsWith(std::span<const std::uint8_t> bytes, std::span<const std::uint8_t> prefix) {
  return bytes.size() >= prefix.size() && std::equal(prefix.begin(), prefix.end(), bytes.begin());
}

// A TurboJPEG decompressor per thread: made once, it holds only the decoder's state.
struct HandleCloser {
  void operator()(void* h) const { tjDestroy(h); }
};
tjhandle decompressor() {
  thread_local std::unique_ptr<void, HandleCloser> handle(tjInitDecompress());
  return handle.get();
}

std::string sizeText(int width, int height) {
  return std::to_string(width) + "x" + std::to_string(height);
}

// Bounds TurboJPEG's int sizes: a span is never larger than this anyway.
bool fitsInt(std::span<const std::uint8_t> bytes) {
  return bytes.size() <= static_cast<std::size_t>(std::numeric_limits<int>::max());
}

}  // namespace

ImageHeader readImageHeader(std::span<const std::uint8_t> bytes) {
  ImageHeader h;
  static constexpr std::uint8_t kJpegStart[3] = {0xFF, 0xD8, 0xFF};
  if (startsWith(bytes, kJpegStart)) {
    h.format = ImageFormat::Jpeg;
    tjhandle tj = decompressor();
    int width = 0, height = 0, subsampling = 0, colorspace = 0;
    if (tj && fitsInt(bytes) &&
        tjDecompressHeader3(tj, bytes.data(), static_cast<unsigned long>(bytes.size()), &width,
                            &height, &subsampling, &colorspace) == 0) {
      h.width = width;
      h.height = height;
      h.gray = colorspace == TJCS_GRAY;
    }
  } else if (startsWith(bytes, kPngSignature)) {
    h.format = ImageFormat::Png;
    // Signature (8), then the IHDR chunk: length 13 (4), "IHDR" (4), width, height.
    static constexpr std::uint8_t kIhdr[4] = {'I', 'H', 'D', 'R'};
    if (bytes.size() >= 24 && bigEndian32(bytes.data() + 8) == 13 &&
        std::equal(kIhdr, kIhdr + 4, bytes.data() + 12)) {
      const std::uint32_t w = bigEndian32(bytes.data() + 16), hh = bigEndian32(bytes.data() + 20);
      // PNG allows up to 2^31 - 1; anything wider than an int is refused as unreadable.
      if (w > 0 && hh > 0 && w <= 0x7FFFFFFFu && hh <= 0x7FFFFFFFu) {
        h.width = static_cast<int>(w);
        h.height = static_cast<int>(hh);
        h.gray = bytes.size() >= 26 && bytes[24] == 8 && bytes[25] == 0;  // bit depth, colour type
      }
    }
  }
  return h;
}

DecodedImage decodeGray(std::span<const std::uint8_t> bytes, cv::Size expected) {
  using Refusal = DecodedImage::Refusal;
  DecodedImage out;
  auto refuse = [&](Refusal r, std::string why) {
    out.gray.release();
    out.refusal = r;
    out.why = std::move(why);
    return out;
  };
  const ImageHeader h = readImageHeader(bytes);
  if (h.format == ImageFormat::Other || !fitsInt(bytes)) {
    return refuse(Refusal::NotAnImage, "not a JPEG or PNG image");
  }
  const std::string format = h.format == ImageFormat::Jpeg ? "JPEG" : "PNG";
  if (h.width == 0) {
    return refuse(Refusal::NotAnImage, "not a readable " + format + " (no size in its header)");
  }
  if (h.width != expected.width || h.height != expected.height) {
    // Checked before decoding: a small file may declare a gigapixel image.
    return refuse(Refusal::WrongSize, format + " declares " + sizeText(h.width, h.height) +
                                          ", the camera is " +
                                          sizeText(expected.width, expected.height));
  }
  cv::Mat& gray = out.gray;
  if (h.format == ImageFormat::Jpeg) {
    gray.create(h.height, h.width, CV_8UC1);
    tjhandle tj = decompressor();
    // No TJFLAG_FASTDCT: the accurate IDCT, as OpenCV's decoder uses, so a
    // frame decodes to the same pixels whichever path took it.  A warning
    // (corrupt or missing entropy data) fails the call too.
    if (!tj || tjDecompress2(tj, bytes.data(), static_cast<unsigned long>(bytes.size()), gray.data,
                             gray.cols, static_cast<int>(gray.step), gray.rows, TJPF_GRAY,
                             TJFLAG_LIMITSCANS) != 0) {
      const bool warning = tj && tjGetErrorCode(tj) == TJERR_WARNING;
      return refuse(Refusal::Corrupt,
                    std::string(warning ? "corrupt JPEG data: " : "cannot decode the JPEG: ") +
                        (tj ? tjGetErrorStr2(tj) : "no decoder"));
    }
  } else {
    const cv::Mat encoded(1, static_cast<int>(bytes.size()), CV_8U,
                          const_cast<std::uint8_t*>(bytes.data()));
    gray = cv::imdecode(encoded, cv::IMREAD_GRAYSCALE);
    if (gray.empty()) return refuse(Refusal::Corrupt, "cannot decode the PNG (corrupt or truncated)");
  }
  if (gray.type() != CV_8UC1 || gray.size() != expected) {  // the header lied
    return refuse(Refusal::Corrupt, format + " decoded to " + sizeText(gray.cols, gray.rows) +
                                        ", the camera is " +
                                        sizeText(expected.width, expected.height));
  }
  return out;
}

}  // namespace microsnap::app
