#include "pipeline/output_folder.hpp"

#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>

#include "grasp/error.hpp"

namespace fcgrasp {
namespace {

namespace fs = std::filesystem;

// What a run writes: an older fcgrasp's folder holds only these (and no marker).
const std::set<std::string>& run_files() {
    static const std::set<std::string> names = {"grasps.json", "grasps.ply", "report.png",
                                                "report.html", "points.pcd", "config.resolved.yaml",
                                                "stages.json", "stages",     OutputFolder::kMarker};
    return names;
}

std::string prefix_for(const fs::path& target) {
    return ".fcgrasp-tmp-" + target.filename().string() + "-";
}

// Temporary folders are named PREFIX<run id>, the run id ending in "-<pid>".
void remove_stale(const fs::path& parent, const std::string& prefix) {
    std::error_code ec;
    for (const auto& entry : fs::directory_iterator(parent, ec)) {
        const std::string name = entry.path().filename().string();
        if (name.rfind(prefix, 0) != 0 || !entry.is_directory(ec)) continue;
        const std::size_t dash = name.rfind('-');
        const long pid = std::strtol(name.c_str() + dash + 1, nullptr, 10);
        if (pid <= 0 || (::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH))
            fs::remove_all(entry.path(), ec);
    }
}

int exchange(const fs::path& a, const fs::path& b) {
#ifdef SYS_renameat2
    return static_cast<int>(
        ::syscall(SYS_renameat2, AT_FDCWD, a.c_str(), AT_FDCWD, b.c_str(), 1u /*EXCHANGE*/));
#else
    errno = ENOSYS;
    return -1;
#endif
}

}  // namespace

bool replaceable_output_folder(const std::string& folder) {
    std::error_code ec;
    const fs::path path(folder);
    if (!fs::exists(path, ec)) return true;
    if (!fs::is_directory(path, ec)) return false;
    if (fs::exists(path / OutputFolder::kMarker, ec)) return true;
    for (const auto& entry : fs::directory_iterator(path, ec)) {
        if (!run_files().count(entry.path().filename().string())) return false;
    }
    return !ec;
}

OutputFolder::OutputFolder(const std::string& target, const std::string& run_id) {
    std::error_code ec;
    fs::path path = fs::absolute(fs::path(target), ec).lexically_normal();
    if (path.has_filename() == false) path = path.parent_path();  // "out/" → "out"
    target_ = path.string();
    if (fs::exists(path, ec) && !fs::is_directory(path, ec))
        throw InputError(target, "exists and is not a folder; give a folder for the outputs");
    if (!replaceable_output_folder(target_))
        throw InputError(target, std::string("is a folder that fcgrasp did not write (no ") +
                                     kMarker +
                                     " marker, and files a run does not write); the outputs "
                                     "replace the whole folder, so give a new or empty folder, "
                                     "e.g. -o out/run1");
    const fs::path parent = path.parent_path();
    fs::create_directories(parent, ec);
    if (ec) throw InputError(target, "cannot create its parent folder: " + ec.message());
    remove_stale(parent, prefix_for(path));
    const fs::path staging = parent / (prefix_for(path) + run_id);
    fs::create_directory(staging, ec);
    if (ec) throw InputError(target, "cannot create the output folder: " + ec.message());
    staging_ = staging.string();
    std::ofstream(staging / kMarker) << "written by fcgrasp run " << run_id << "\n";
}

OutputFolder::~OutputFolder() {
    std::error_code ec;
    if (!committed_) fs::remove_all(staging_, ec);
}

void OutputFolder::commit() {
    std::error_code ec;
    const fs::path target(target_), staging(staging_);
    if (!replaceable_output_folder(target_))
        throw InputError(target_,
                         "changed during the run and is no longer a folder fcgrasp "
                         "wrote; the new outputs were not moved into place");
    if (!fs::exists(target, ec)) {
        fs::rename(staging, target, ec);
        if (ec) throw InputError(target_, "cannot move the outputs into place: " + ec.message());
        committed_ = true;
        return;
    }
    if (exchange(staging, target) == 0) {
        committed_ = true;
        fs::remove_all(staging, ec);  // now the old outputs
        return;
    }
    // No renameat2 (old kernel or file system): move the old set aside, then the new one in.
    const fs::path old = staging.string() + "-old";
    fs::rename(target, old, ec);
    if (ec) throw InputError(target_, "cannot replace the old outputs: " + ec.message());
    fs::rename(staging, target, ec);
    if (ec) {
        std::error_code back;
        fs::rename(old, target, back);
        throw InputError(target_, "cannot move the outputs into place: " + ec.message());
    }
    committed_ = true;
    fs::remove_all(old, ec);
}

}  // namespace fcgrasp
