// Fuzzes the pipeline config loader (YAML text -> validated stages and parameters).
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz/fuzz_common.hpp"
#include "pipeline/config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    using namespace fcgrasp;
    const std::string text(reinterpret_cast<const char*>(data), size);
    // Relative paths resolve into an empty folder, so the loader's header peeks find no files.
    fuzz::expect_input_errors_only([&] { parse_pipeline_config(text, "/nonexistent"); });
    return 0;
}
