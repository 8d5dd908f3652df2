#pragma once
/// Helpers shared by the fuzz targets.
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <string>
#include <string_view>

#include "grasp/error.hpp"

namespace fcgrasp::fuzz {

/// A file in /tmp (or $TMPDIR) private to this process, rewritten for every input.
inline std::string scratch_path(const std::string& extension) {
    const char* dir = std::getenv("TMPDIR");
    return std::string(dir ? dir : "/tmp") + "/fcgrasp_fuzz_" + std::to_string(::getpid()) +
           extension;
}

inline void write_file(const std::string& path, std::string_view bytes) {
    std::ofstream(path, std::ios::binary | std::ios::trunc).write(bytes.data(), bytes.size());
}

/// Runs `f`: an InputError is the expected outcome of bad input; any other exception would reach
/// the CLI as "internal" (exit 1), which is a bug, so it aborts and libFuzzer keeps the input.
template <class F>
void expect_input_errors_only(F&& f) {
    try {
        f();
    } catch (const InputError&) {
    } catch (const std::exception& e) {
        std::fprintf(stderr, "fuzz: unexpected exception (not InputError): %s\n", e.what());
        std::abort();
    }
}

}  // namespace fcgrasp::fuzz
