#pragma once
/// The one way the project writes an output file: to a temporary name beside it, then a rename,
/// so a reader never sees a half-written file and a failed write leaves the old file (or none).
#include <string>

namespace fcgrasp {

/// Writes `bytes` to `path` via `path` + ".tmp-<pid>" (the process id, so two processes writing
/// the same path do not share a temporary) and a rename. The folder of `path` must exist. Throws
/// InputError(path, ...) if the file cannot be created, written or moved into place; the
/// temporary is removed then.
void write_file_atomically(const std::string& path, const std::string& bytes);

}  // namespace fcgrasp
