#include "report/text.hpp"

#include <cstdio>
#include <sstream>

namespace fcgrasp {

std::string format_fixed(double value, int decimals) {
    char buffer[64];
    std::snprintf(buffer, sizeof(buffer), "%.*f", decimals, value);
    return buffer;
}

std::string ascii(const std::string& text) {
    std::string out;
    for (const char c : text) out += (static_cast<unsigned char>(c) < 128) ? c : '?';
    return out;
}

std::vector<std::string> wrap_lines(const std::string& text, double font_scale, int thickness,
                                    int width_px) {
    std::vector<std::string> lines;
    std::string line, word;
    std::istringstream words(ascii(text));
    while (words >> word) {
        const std::string candidate = line.empty() ? word : line + " " + word;
        int baseline = 0;
        if (!line.empty() &&
            cv::getTextSize(candidate, kReportFont, font_scale, thickness, &baseline).width >
                width_px) {
            lines.push_back(line);
            line = word;
        } else {
            line = candidate;
        }
    }
    if (!line.empty()) lines.push_back(line);
    return lines;
}

void draw_caption(cv::Mat& panel, const std::string& title, const std::string& line1,
                  const std::string& line2) {
    cv::putText(panel, ascii(title), {18, 38}, kReportFont, 0.9, cv::Scalar(20, 20, 20), 2,
                cv::LINE_AA);
    int y = 64;
    for (const std::string& line : {line1, line2}) {
        if (line.empty()) continue;
        cv::putText(panel, ascii(line), {20, y}, kReportFont, 0.5, cv::Scalar(90, 90, 90), 1,
                    cv::LINE_AA);
        y += 22;
    }
}

}  // namespace fcgrasp
