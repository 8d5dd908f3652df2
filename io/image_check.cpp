#include "io/image_check.hpp"

#include "grasp/error.hpp"

namespace fcgrasp {

namespace {

constexpr std::string_view kPngSignature("\x89PNG\r\n\x1a\n", 8);

std::uint64_t read_uint(std::string_view bytes, std::size_t at, std::size_t size,
                        bool little_endian) {
    std::uint64_t value = 0;
    for (std::size_t i = 0; i < size; ++i) {
        const auto byte = static_cast<std::uint64_t>(
            static_cast<unsigned char>(bytes[little_endian ? at + size - 1 - i : at + i]));
        value = (value << 8) | byte;
    }
    return value;
}

// PNG: the IHDR chunk must come first (PNG specification, section 5.6).
EncodedImageInfo png_info(const std::string& subject, std::string_view bytes) {
    if (bytes.size() < 8 + 8 + 13 || bytes.substr(12, 4) != "IHDR" ||
        read_uint(bytes, 8, 4, false) != 13) {
        throw InputError(subject, "truncated or corrupt PNG: no IHDR chunk after the signature");
    }
    EncodedImageInfo info;
    info.format = "PNG";
    info.width = read_uint(bytes, 16, 4, false);
    info.height = read_uint(bytes, 20, 4, false);
    return info;
}

// Classic TIFF (TIFF 6.0 section 2): 8-byte header, then the first IFD of 12-byte entries.
EncodedImageInfo tiff_info(const std::string& subject, std::string_view bytes) {
    const bool little = bytes[0] == 'I';
    const auto u16 = [&](std::size_t at) { return read_uint(bytes, at, 2, little); };
    const auto u32 = [&](std::size_t at) { return read_uint(bytes, at, 4, little); };
    if (bytes.size() < 8) throw InputError(subject, "truncated TIFF: the header needs 8 bytes");
    const std::uint64_t ifd = u32(4);
    if (ifd < 8 || ifd > bytes.size() - 2) {
        throw InputError(subject, "corrupt TIFF: the first IFD offset " + std::to_string(ifd) +
                                      " lies outside the " + std::to_string(bytes.size()) +
                                      "-byte file");
    }
    const std::uint64_t entries = u16(ifd);
    if (entries > (bytes.size() - ifd - 2) / 12) {
        throw InputError(subject, "truncated TIFF: the first IFD declares " +
                                      std::to_string(entries) +
                                      " entries past the end of the file");
    }
    EncodedImageInfo info;
    info.format = "TIFF";
    for (std::uint64_t e = 0; e < entries; ++e) {
        const std::size_t at = ifd + 2 + 12 * e;
        const std::uint64_t tag = u16(at), type = u16(at + 2), count = u32(at + 4);
        if (tag != 256 && tag != 257) continue;  // ImageWidth, ImageLength
        if (count != 1 || (type != 3 && type != 4)) {
            throw InputError(
                subject, "corrupt TIFF: " + std::string(tag == 256 ? "ImageWidth" : "ImageLength") +
                             " must be one SHORT or LONG");
        }
        const std::uint64_t value = type == 3 ? u16(at + 8) : u32(at + 8);
        (tag == 256 ? info.width : info.height) = value;
    }
    return info;
}

}  // namespace

EncodedImageInfo check_encoded_image(const std::string& subject, std::string_view bytes,
                                     const std::string& what) {
    EncodedImageInfo info;
    if (bytes.substr(0, 8) == kPngSignature) {
        info = png_info(subject, bytes);
    } else if (bytes.substr(0, 4) == std::string_view("II*\0", 4) ||
               bytes.substr(0, 4) == std::string_view("MM\0*", 4)) {
        info = tiff_info(subject, bytes);
    } else {
        throw InputError(subject, "cannot be decoded as an image; expected " + what);
    }
    if (info.width == 0 || info.height == 0) {
        throw InputError(subject, "the " + info.format + " header gives a size of " +
                                      std::to_string(info.width) + "x" +
                                      std::to_string(info.height) +
                                      " pixels; an image needs at "
                                      "least 1x1");
    }
    if (info.width > kMaxImagePixels || info.height > kMaxImagePixels ||
        info.width * info.height > kMaxImagePixels) {
        throw InputError(subject, "the " + info.format + " header gives " +
                                      std::to_string(info.width) + "x" +
                                      std::to_string(info.height) +
                                      " pixels; at most 67108864 (8192x8192) are accepted");
    }
    return info;
}

}  // namespace fcgrasp
