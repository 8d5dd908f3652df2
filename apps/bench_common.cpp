// What the benchmarks share: medians, number formatting, the machine line, and rewriting a
// section of BENCHMARKS.md.
#include "apps/bench_common.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <thread>

#include "io/atomic_file.hpp"

namespace fcgrasp {

double median(std::vector<double> v) {
    if (v.empty()) return std::nan("");
    std::sort(v.begin(), v.end());
    const std::size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::string fmt(double x, int precision) {
    if (!std::isfinite(x)) return "-";
    std::ostringstream s;
    if (x != 0.0 && std::abs(x) < 0.01)
        s << std::setprecision(2) << std::scientific << x;
    else
        s << std::setprecision(precision) << std::fixed << x;
    return s.str();
}

std::string machine() {
    std::ifstream cpu("/proc/cpuinfo");
    std::string line, model = "unknown CPU";
    while (std::getline(cpu, line))
        if (line.rfind("model name", 0) == 0) {
            model = line.substr(line.find(':') + 2);
            break;
        }
    std::ifstream load("/proc/loadavg");
    std::string one_minute = "?";
    load >> one_minute;
    return model + ", " + std::to_string(std::thread::hardware_concurrency()) +
           " hardware threads (load average " + one_minute + " at the start)";
}

/// Replaces the text between the section's markers in `path` (appending the section if absent).
void write_section(const std::string& path, const std::string& name, const std::string& body) {
    const std::string begin = "<!-- BEGIN " + name + " -->", end = "<!-- END " + name + " -->";
    std::string text;
    if (std::ifstream in(path); in) text.assign(std::istreambuf_iterator<char>(in), {});
    const std::string section = begin + "\n" + body + end;
    const auto b = text.find(begin), e = text.find(end);
    if (b != std::string::npos && e != std::string::npos && e > b)
        text.replace(b, e + end.size() - b, section);
    else
        text += (text.empty() || text.back() == '\n' ? "" : "\n") + section + "\n";
    write_file_atomically(path, text);
}

}  // namespace fcgrasp
