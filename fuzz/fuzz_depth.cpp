// Fuzzes the depth-image path: our header checks on the encoded bytes come before OpenCV decodes
// them, then the decoded image goes through depth_to_cloud's checks; the same bytes are also read
// as an intrinsics file (JSON and YAML).
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "fuzz/fuzz_common.hpp"
#include "io/image_check.hpp"
#include "pipeline/sources/depth.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace fcgrasp;
    const std::string_view bytes(reinterpret_cast<const char*>(data), size);
    bool valid = false;
    EncodedImageInfo info;
    fuzz::expect_input_errors_only([&] {
        info = check_encoded_image("fuzz.png", bytes, "a depth image");
        valid = true;
    });
    // A tiny, highly compressed PNG can hold the largest accepted image; the cloud of 2^26
    // points would exceed libFuzzer's memory limit, so only the header check sees those.
    if (valid && info.width * info.height <= (std::uint64_t{1} << 20)) {
        static const std::string image = fuzz::scratch_path(".png");
        fuzz::write_file(image, bytes);
        fuzz::expect_input_errors_only([&] {
            depth_to_cloud(image, Intrinsics{525.0, 525.0, 319.5, 239.5});
        });
    } else if (!valid) {
        static const std::string json = fuzz::scratch_path(".json");
        static const std::string yaml = fuzz::scratch_path(".yaml");
        fuzz::write_file(json, bytes);
        fuzz::write_file(yaml, bytes);
        fuzz::expect_input_errors_only([&] { read_intrinsics(json); });
        fuzz::expect_input_errors_only([&] { read_intrinsics(yaml); });
    }
    return 0;
}
