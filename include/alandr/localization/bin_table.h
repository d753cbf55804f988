// SPDX-License-Identifier: BSD-3-Clause
// BinTable: a flat open-addressing hash map from histogram bin keys (non-negative 64-bit integers, as poseBinKey and
// the clustering pack them) to small integers, for the filter's per-update binning (KLD-sampling, clustering).
// std::unordered_map allocates one node per bin and hashes through a prime modulus; on a spread set (recovery,
// global localisation: thousands of bins per update) that dominated the clustering. One array, sized at
// construction so that it stays at most half full, Fibonacci hashing and linear probing.
#ifndef ALANDR_LOCALIZATION_BIN_TABLE_H
#define ALANDR_LOCALIZATION_BIN_TABLE_H

#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

namespace alandr
{
namespace localization
{
class BinTable
{
public:
  /// A table for up to max_keys distinct keys. Example: BinTable t(8); t.insert(5, 0); t.find(5) == 0, t.find(6) == -1.
  explicit BinTable(size_t max_keys)
  {
    size_t capacity = 16;
    int bits = 4;
    while (capacity < 2 * max_keys)
    {
      capacity <<= 1;
      ++bits;
    }
    keys_.assign(capacity, EMPTY);
    values_.resize(capacity);
    mask_ = capacity - 1;
    shift_ = 64 - bits;
  }

  /// The value stored for key (>= 0), or -1.
  int find(int64_t key) const
  {
    for (size_t i = slot(key);; i = (i + 1) & mask_)
    {
      if (keys_[i] == key)
      {
        return values_[i];
      }
      if (keys_[i] == EMPTY)
      {
        return -1;
      }
    }
  }

  /// The value of key (>= 0); a new key gets `value`. Returns {value, true when key was new}. Precondition: fewer
  /// than max_keys distinct keys were inserted before.
  std::pair<int, bool> insert(int64_t key, int value)
  {
    for (size_t i = slot(key);; i = (i + 1) & mask_)
    {
      if (keys_[i] == key)
      {
        return {values_[i], false};
      }
      if (keys_[i] == EMPTY)
      {
        keys_[i] = key;
        values_[i] = value;
        ++size_;
        return {value, true};
      }
    }
  }

  /// Distinct keys inserted.
  size_t size() const
  {
    return size_;
  }

private:
  static constexpr int64_t EMPTY = -1;

  // Inlined: called once per particle and per neighbour bin in every filter update.
  size_t slot(int64_t key) const
  {
    return static_cast<size_t>((static_cast<uint64_t>(key) * 0x9E3779B97F4A7C15ull) >> shift_) & mask_;
  }

  std::vector<int64_t> keys_;
  std::vector<int> values_;
  size_t mask_ = 0;
  int shift_ = 60;
  size_t size_ = 0;
};
}  // namespace localization
}  // namespace alandr

#endif  // ALANDR_LOCALIZATION_BIN_TABLE_H
