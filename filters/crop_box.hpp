#pragma once
/// crop_box: keeps the points inside an axis-aligned box of the world frame.
#include <array>

#include "filters/stage.hpp"

namespace fcgrasp {

struct CropBoxParams {
    std::array<double, 3> min = {-1.0, -1.0, -1.0};  ///< box corner, world frame, metres
    std::array<double, 3> max = {1.0, 1.0, 1.0};     ///< box corner, world frame, metres, > min
    /// Throws InputError("crop_box", ...) unless every bound is finite and min < max per axis.
    void validate() const;
    /// The YAML keys in order, as v(key, member, doc): the registry reads, writes and
    /// documents the parameters through this (no YAML here).
    template <class V>
    void visit(V& v) {
        v("min", min, "box corner, metres");
        v("max", max, "opposite box corner, metres, > min");
    }
};

class CropBox : public Stage<CropBox> {
  public:
    using Params = CropBoxParams;
    static constexpr const char* kName = "crop_box";
    static constexpr const char* kDoc = "keep the points inside an axis-aligned box (world frame)";
    /// Needs nothing; selects.
    StageContract contract() const;
    explicit CropBox(const Params& p);
    /// Keeps the points with min <= p <= max on every axis (bounds included), in input order.
    /// Counter "outside_dropped". Throws InputError if no point is inside.
    StageOutput compute(const Cloud& in, PipelineContext& context, StageReport& report) const;

  private:
    Params params_;
};

}  // namespace fcgrasp
