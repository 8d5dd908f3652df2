#include "filters/crop_box.hpp"

#include <cmath>

#include "filters/stages_common.hpp"
#include "grasp/error.hpp"

namespace fcgrasp {

void CropBoxParams::validate() const {
    static const char* const kAxis[3] = {"x", "y", "z"};
    for (int a = 0; a < 3; ++a) {
        if (!std::isfinite(min[a]) || !std::isfinite(max[a])) {
            throw InputError(CropBox::kName, std::string("min/max ") + kAxis[a] + " = " +
                                                 number_text(min[a]) + "/" + number_text(max[a]) +
                                                 " must be finite");
        }
        if (!(min[a] < max[a])) {
            throw InputError(CropBox::kName, std::string("min ") + kAxis[a] + " = " +
                                                 number_text(min[a]) + " must be < max " +
                                                 kAxis[a] + " = " + number_text(max[a]));
        }
    }
}

StageContract CropBox::contract() const {
    StageContract c;
    c.selects = true;
    return c;
}

CropBox::CropBox(const Params& p) : params_(p) { params_.validate(); }

StageOutput CropBox::compute(const Cloud& in, PipelineContext&, StageReport& report) const {
    const Eigen::Vector3d lo(params_.min[0], params_.min[1], params_.min[2]);
    const Eigen::Vector3d hi(params_.max[0], params_.max[1], params_.max[2]);
    std::vector<std::uint32_t> keep;
    for (std::size_t i = 0; i < in.size(); ++i) {
        const Eigen::Vector3d p = in.positions[i].cast<double>();
        if ((p.array() >= lo.array()).all() && (p.array() <= hi.array()).all()) {
            keep.push_back(static_cast<std::uint32_t>(i));
        }
    }
    report.add("outside_dropped", static_cast<double>(in.size() - keep.size()));
    require_points_left(kName, keep.size(), in.size(),
                        "no point lies inside the box min " + vector_text(lo) + " max " +
                            vector_text(hi) + "; check min/max (world frame, metres)");
    return StageOutput::selection(std::move(keep));
}

}  // namespace fcgrasp
