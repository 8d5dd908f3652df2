#pragma once
/// Outputs a run can do without (the picture, the PLY): a failure to write one becomes a warning
/// in grasps.json instead of failing the run.
#include <functional>
#include <string>
#include <vector>

namespace fcgrasp {

/// Runs `write`, which makes the optional output `name` (a file name such as "report.png").
/// Returns true if it returned; if it threw, appends "<name>: <what()>" ("<name>: unknown error"
/// for an exception not derived from std::exception) to `warnings` and returns false.
bool write_optional_output(const std::string& name, const std::function<void()>& write,
                           std::vector<std::string>& warnings);

}  // namespace fcgrasp
