#include "pipeline/optional_output.hpp"

#include <exception>

namespace fcgrasp {

bool write_optional_output(const std::string& name, const std::function<void()>& write,
                           std::vector<std::string>& warnings) {
    try {
        write();
        return true;
    } catch (const std::exception& e) {
        warnings.push_back(name + ": " + e.what());
    } catch (...) {
        warnings.push_back(name + ": unknown error");
    }
    return false;
}

}  // namespace fcgrasp
