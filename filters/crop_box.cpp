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

StageContract CropBox::contract() { return {0, 0, kFieldOrganised}; }

CropBox::CropBox(const Params& p) : params_(p) { params_.validate(); }

Cloud CropBox::run(const Cloud& in, StageReport& report) const {
    check_stage_input(kName, in);
    const Eigen::Vector3d lo(params_.min[0], params_.min[1], params_.min[2]);
    const Eigen::Vector3d hi(params_.max[0], params_.max[1], params_.max[2]);
    std::vector<std::uint32_t> keep;
    std::size_t non_finite = 0;
    for (std::size_t i = 0; i < in.size(); ++i) {
        const Eigen::Vector3d& p = in.positions[i];
        if (!p.allFinite()) {
            ++non_finite;
            continue;
        }
        if ((p.array() >= lo.array()).all() && (p.array() <= hi.array()).all()) {
            keep.push_back(static_cast<std::uint32_t>(i));
        }
    }
    report.add("non_finite_dropped", static_cast<double>(non_finite));
    report.add("outside_dropped", static_cast<double>(in.size() - non_finite - keep.size()));
    require_points_left(kName, keep.size(), in.size(),
                        "no point lies inside the box min " + vector_text(lo) + " max " +
                            vector_text(hi) + "; check min/max (world frame, metres)");
    return in.subset(keep);
}

}  // namespace fcgrasp
