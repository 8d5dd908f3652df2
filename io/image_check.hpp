#pragma once
/// Checks of an encoded image's header, run before OpenCV decodes it: OpenCV allocates the pixel
/// buffer from the header's width and height, so a lying header must be stopped here.
#include <cstdint>
#include <string>
#include <string_view>

namespace fcgrasp {

/// What a PNG or TIFF header declares (the first image of a TIFF).
struct EncodedImageInfo {
    std::string format;  ///< "PNG" or "TIFF"
    std::uint64_t width = 0, height = 0;
};

/// Largest image accepted, pixels (8192 x 8192); depth cameras give about 1 Mpixel.
constexpr std::uint64_t kMaxImagePixels = std::uint64_t{1} << 26;

/// Reads the width and height from a PNG (IHDR) or classic TIFF (first IFD) held in `bytes`.
/// Throws InputError(subject, "cannot be decoded as an image; expected <what>") when the bytes
/// are neither, and InputError(subject, ...) for a truncated or malformed header, a width or
/// height of 0, or more than kMaxImagePixels pixels. Reads only within `bytes`.
EncodedImageInfo check_encoded_image(const std::string& subject, std::string_view bytes,
                                     const std::string& what);

}  // namespace fcgrasp
