#pragma once
/// What the benchmarks share: medians, number formatting, the machine line, and rewriting a
/// section of BENCHMARKS.md.
#include <string>
#include <vector>

namespace fcgrasp {

/// The median of `v`, NaN when empty.
double median(std::vector<double> v);
/// `x` with `precision` decimals, in scientific notation below 0.01, "-" when not finite.
std::string fmt(double x, int precision = 3);
/// The CPU model, hardware threads and the one-minute load average now.
std::string machine();
/// Replaces the text between the section's markers (`<!-- BEGIN name -->`, `<!-- END name -->`)
/// in `path`, appending the section if absent; written atomically.
void write_section(const std::string& path, const std::string& name, const std::string& body);

}  // namespace fcgrasp
