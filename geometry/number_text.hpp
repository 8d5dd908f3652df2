#pragma once
/// The one shortest-round-trip number formatter, for messages and documents.
#include <string>

namespace fcgrasp {

/// `value` in the shortest text that reads back as the same double ("0.004", not "0.004000";
/// "1e-06"; "nan", "inf", "-inf"), so that messages neither hide nor invent digits. Locale
/// independent (std::to_chars).
std::string number_text(double value);

}  // namespace fcgrasp
