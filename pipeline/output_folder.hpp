#pragma once
/// The output folder of a run: written privately, then swapped into place in one step.
#include <string>

namespace fcgrasp {

/// A run's outputs are written to a fresh sibling folder `.fcgrasp-tmp-NAME-RUNID` of the target
/// and moved into place together by commit(): a rename when the target does not exist, else an
/// atomic exchange (renameat2 RENAME_EXCHANGE) followed by removing the old outputs. So a reader
/// sees either the old set or the new one, never a mixture, and a failed or killed run changes
/// nothing. The target is replaced only when fcgrasp wrote it: it holds the marker file
/// `.fcgrasp-output`, or only files that a run writes (outputs of an older fcgrasp), or nothing.
/// Anything else (a user's folder such as `-o .`) is refused before the run starts.
class OutputFolder {
  public:
    /// The marker file in every folder fcgrasp writes.
    static constexpr const char* kMarker = ".fcgrasp-output";

    /// Checks `target`, removes stale temporary folders of killed runs beside it (those whose
    /// process is gone) and creates this run's temporary folder. Throws InputError(target, ...)
    /// if the target is a user's folder, not a folder, or cannot be written.
    OutputFolder(const std::string& target, const std::string& run_id);
    /// Removes the temporary folder unless committed.
    ~OutputFolder();
    OutputFolder(const OutputFolder&) = delete;
    OutputFolder& operator=(const OutputFolder&) = delete;

    /// Where to write the files now.
    const std::string& staging() const { return staging_; }
    const std::string& target() const { return target_; }
    /// Moves the staged folder into place (see the class). Throws InputError(target, ...).
    void commit();

  private:
    std::string target_, staging_;
    bool committed_ = false;
};

/// True when `folder` may be replaced by a run's outputs (see OutputFolder); false for a user's
/// folder. A missing folder may be.
bool replaceable_output_folder(const std::string& folder);

}  // namespace fcgrasp
