#include "geometry/number_text.hpp"

#include <charconv>
#include <system_error>

namespace fcgrasp {

std::string number_text(double value) {
    char buffer[64];
    const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
    if (result.ec != std::errc()) return std::to_string(value);
    return std::string(buffer, result.ptr);
}

}  // namespace fcgrasp
