#pragma once
/// Where a result came from: the program's version, a SHA-256 of every input file and the
/// resolved configuration (the `provenance` block of grasps.json).
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "pipeline/config.hpp"

namespace fcgrasp {

/// The SHA-256 of a file's bytes as 64 lowercase hex digits. Throws InputError(path, ...) if the
/// file cannot be read.
std::string sha256_file(const std::string& path);

/// The SHA-256 of `text`'s bytes as 64 lowercase hex digits (stable ids: batch items' names and
/// shards).
std::string sha256_text(const std::string& text);

/// The input files a configured source reads: its path(s), scans, frames, masks, intrinsics,
/// trajectory and conf files, and the scans a conf file lists. In the order given, no duplicates.
std::vector<std::string> source_input_files(const YAML::Node& source);

/// {"program": "fcgrasp", "version": ..., "config": {"path", "sha256"} (when from a file),
///  "inputs": [{"path", "sha256", "bytes"}], "resolved_config": {...}}.
nlohmann::json provenance(const PipelineConfig& config);

/// The program version (the CMake project version).
const char* program_version();

}  // namespace fcgrasp
