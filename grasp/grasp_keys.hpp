#pragma once
/// A grasp's 64-bit identity and the sets that count and index grasps by it.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "grasp/numeric.hpp"
#include "grasp/types.hpp"

namespace fcgrasp {

/// A grasp's identity: its four ascending indices, 16 bits each, the first in the highest bits so
/// that keys sort lexicographically (never 0: the last index is >= 3).
inline std::uint64_t key_of(const ContactIndices& q) {
    return std::uint64_t{q[0]} << 48 | std::uint64_t{q[1]} << 32 | std::uint64_t{q[2]} << 16 |
           std::uint64_t{q[3]};
}

/// Open-addressing map from non-zero 64-bit keys to 32-bit values (a set when the values are
/// unused): 12 bytes a slot, at most half full, so 24 to 48 bytes a key.
class KeyIndex {
  public:
    static constexpr std::uint32_t kAbsent = 0xFFFFFFFFu;

    /// Inserts key -> value unless key is present; returns the value the key now maps to (the
    /// old one if it was present, so `insert(k, v) != v` means "already there").
    std::uint32_t insert(std::uint64_t key, std::uint32_t value) {
        if (2 * (size_ + 1) > keys_.size()) grow();
        std::size_t i = slot_of(key);
        while (keys_[i] != 0) {
            if (keys_[i] == key) return values_[i];
            i = (i + 1) & (keys_.size() - 1);
        }
        keys_[i] = key;
        values_[i] = value;
        ++size_;
        return value;
    }
    /// Set use: adds key (value 0); true if it was not present.
    bool add(std::uint64_t key) {
        const std::size_t before = size_;
        insert(key, 0);
        return size_ != before;
    }
    /// Sets the value of a present key.
    void assign(std::uint64_t key, std::uint32_t value) {
        for (std::size_t i = slot_of(key); keys_[i] != 0; i = (i + 1) & (keys_.size() - 1))
            if (keys_[i] == key) {
                values_[i] = value;
                return;
            }
    }
    /// The value of key, or kAbsent.
    std::uint32_t find(std::uint64_t key) const {
        if (keys_.empty()) return kAbsent;
        for (std::size_t i = slot_of(key); keys_[i] != 0; i = (i + 1) & (keys_.size() - 1))
            if (keys_[i] == key) return values_[i];
        return kAbsent;
    }
    std::size_t size() const { return size_; }
    std::size_t bytes() const { return keys_.capacity() * 8 + values_.capacity() * 4; }
    void clear() {
        std::vector<std::uint64_t>().swap(keys_);
        std::vector<std::uint32_t>().swap(values_);
        size_ = 0;
    }

  private:
    std::size_t slot_of(std::uint64_t key) const {
        return detail::splitmix64(key) & (keys_.size() - 1);
    }
    void grow() {
        std::vector<std::uint64_t> old_keys = std::move(keys_);
        std::vector<std::uint32_t> old_values = std::move(values_);
        const std::size_t slots = std::max<std::size_t>(64, old_keys.size() * 2);
        keys_.assign(slots, 0);
        values_.assign(slots, 0);
        size_ = 0;
        for (std::size_t i = 0; i < old_keys.size(); ++i)
            if (old_keys[i] != 0) insert(old_keys[i], old_values[i]);
    }
    std::vector<std::uint64_t> keys_;
    std::vector<std::uint32_t> values_;
    std::size_t size_ = 0;
};

/// HyperLogLog (Flajolet et al. 2007, with the small-range correction by linear counting) over
/// 2^14 one-byte registers: an estimate of the number of distinct keys added, in 16 KB whatever
/// their number, with relative standard error 1.04 / sqrt(2^14) = 0.81%. Adding a key twice
/// changes nothing, and the registers of two counters merge by maximum, so the estimate depends
/// only on the set of keys added, not on their order or on which counter saw them.
class DistinctCounter {
  public:
    static constexpr int kBits = 14;
    static constexpr double kRelativeError = 1.04 / 128.0;  ///< 1.04 / sqrt(2^kBits)

    void add(std::uint64_t key) {
        const std::uint64_t h = detail::splitmix64(key ^ 0x5851F42D4C957F2Dull);
        const std::size_t r = h >> (64 - kBits);
        const std::uint64_t rest = h << kBits;  // the other 50 bits, then zeros
        const auto rank = static_cast<std::uint8_t>(
            rest == 0 ? 64 - kBits + 1 : std::min(__builtin_clzll(rest) + 1, 64 - kBits + 1));
        registers_[r] = std::max(registers_[r], rank);
    }
    void merge(const DistinctCounter& other) {
        for (std::size_t i = 0; i < registers_.size(); ++i)
            registers_[i] = std::max(registers_[i], other.registers_[i]);
    }
    double estimate() const {
        constexpr double m = double{1 << kBits};
        const double alpha = 0.7213 / (1.0 + 1.079 / m);
        double sum = 0.0;
        int zeros = 0;
        for (const std::uint8_t r : registers_) {
            sum += std::ldexp(1.0, -r);
            zeros += r == 0;
        }
        const double raw = alpha * m * m / sum;
        if (raw <= 2.5 * m && zeros > 0) return m * std::log(m / zeros);  // linear counting
        return raw;
    }

  private:
    std::array<std::uint8_t, std::size_t{1} << kBits> registers_{};
};

}  // namespace fcgrasp
