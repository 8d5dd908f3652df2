#pragma once
/// Small numeric helpers shared by the grasp library: π and the splitmix64 mixer.
#include <cstdint>

namespace fcgrasp::detail {

/// π to double precision.
inline constexpr double kPi = 3.14159265358979323846;

/// The increment of Vigna's splitmix64 generator (2^64 / the golden ratio, odd).
inline constexpr std::uint64_t kSplitmix64Gamma = 0x9E3779B97F4A7C15ull;

/// splitmix64 as a pure function: the output of a splitmix64 generator whose state was `x`
/// before the step. A generator is `out = splitmix64(state); state += kSplitmix64Gamma;`. Also a
/// good 64-bit hash (a bijection). Portable: every machine gives the same values.
constexpr std::uint64_t splitmix64(std::uint64_t x) {
    x += kSplitmix64Gamma;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return x ^ (x >> 31);
}

}  // namespace fcgrasp::detail
