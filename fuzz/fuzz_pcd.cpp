// Fuzzes our PCD header and size checks (in memory) and then both PCD readers, which call PCL
// only after those checks pass: anything PCL would crash on must have been stopped before.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "fuzz/fuzz_common.hpp"
#include "io/pcd.hpp"
#include "io/pcd_header.hpp"
#include "pipeline/sources/scan.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace fcgrasp;
    const std::string_view bytes(reinterpret_cast<const char*>(data), size);
    bool valid = false;
    fuzz::expect_input_errors_only([&] {
        check_pcd_bytes("fuzz.pcd", bytes);
        valid = true;
    });
    if (!valid) return 0;
    static const std::string path = fuzz::scratch_path(".pcd");
    fuzz::write_file(path, bytes);
    fuzz::expect_input_errors_only([&] { read_surface_points_pcd(path); });
    fuzz::expect_input_errors_only([&] { load_scan(path); });
    return 0;
}
