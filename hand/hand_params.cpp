#include "hand/hand_params.hpp"

#include <algorithm>
#include <cstdint>
#include <limits>

namespace fcgrasp::hand {
namespace {

std::uint64_t splitmix(std::uint64_t& state) {
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

}  // namespace

std::pair<double, double> tip_distance_range(const HandModel& model) {
    constexpr int kSamples = 4096;
    std::uint64_t state = 0x7A11D157ull;
    double least = std::numeric_limits<double>::infinity(), most = 0.0;
    Eigen::VectorXd q(model.dof());
    const Eigen::Isometry3d root = Eigen::Isometry3d::Identity();
    for (int s = 0; s < kSamples; ++s) {
        for (int j = 0; j < model.dof(); ++j) {
            const double u = static_cast<double>(splitmix(state) >> 11) * 0x1.0p-53;
            q[j] = model.lower()[j] + u * (model.upper()[j] - model.lower()[j]);
        }
        std::array<Eigen::Vector3d, 4> tips;
        for (int t = 0; t < 4; ++t) tips[t] = model.tip_centre(t, root, q);
        for (int a = 0; a < 4; ++a)
            for (int b = a + 1; b < 4; ++b) {
                const double d = (tips[a] - tips[b]).norm();
                least = std::min(least, d);
                most = std::max(most, d);
            }
    }
    return {least, most};
}

void derive_hand_params(const HandModel& model, HandParams& hand) {
    if (hand.max_span > 0.0 && hand.min_contact_separation > 0.0) return;
    const auto [least, most] = tip_distance_range(model);
    const double r = model.tip_radius();
    if (hand.max_span == 0.0) hand.max_span = 1.05 * (most + 2.0 * r);
    if (hand.min_contact_separation == 0.0)
        hand.min_contact_separation = std::max(0.0, 0.95 * (least - 2.0 * r));
}

void attach_hand(PlanParams& plan, std::shared_ptr<const HandModel> model,
                 std::shared_ptr<const Obstacles> obstacles, const SolverParams& params) {
    const HandSolver solver(model, std::move(obstacles), params);
    plan.hand_check = solver.check();
    plan.hand_info = std::make_shared<const HandInfo>(model->info());
    derive_hand_params(*model, plan.hand);
}

}  // namespace fcgrasp::hand
