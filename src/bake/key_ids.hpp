// SPDX-License-Identifier: Apache-2.0
// Dense ids for 64-bit keys from an open-addressed table: grouping a chart's
// or a mesh's edges by key in one pass, where sorting them all cost more than
// the work they serve.
#pragma once

#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

namespace cpc::bake {

// The bits of a 64-bit key mixed (splitmix64's finaliser).
inline uint64_t mix_bits(uint64_t x) {
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return x ^ (x >> 31);
}

// A power of two at least twice `count`: a table of that many slots stays at most half full.
inline std::size_t slot_count(std::size_t count) {
    std::size_t size = 16;
    while (size < 2 * count) size *= 2;
    return size;
}

// Ids 0, 1, 2, ... for keys (any but ~0) in the order first met; callers keep
// what belongs to a key in arrays indexed by its id.  `expected` sizes the
// table; it grows past it.
class KeyIds {
public:
    explicit KeyIds(std::size_t expected) : keys_(slot_count(expected), kFree), ids_(keys_.size()) {}

    // The key's id, and whether the key was new.
    std::pair<uint32_t, bool> insert(uint64_t key) {
        std::size_t s = slot(key);
        if (keys_[s] == key) return {ids_[s], false};
        if (2 * (count_ + 1) > keys_.size()) {
            grow();
            s = slot(key);
        }
        keys_[s] = key;
        ids_[s] = count_;
        return {count_++, true};
    }

    uint32_t size() const { return count_; }

private:
    static constexpr uint64_t kFree = ~uint64_t(0);

    // The key's slot, or the free slot where it would go.
    std::size_t slot(uint64_t key) const {
        const std::size_t mask = keys_.size() - 1;
        std::size_t s = std::size_t(mix_bits(key)) & mask;
        while (keys_[s] != kFree && keys_[s] != key) s = (s + 1) & mask;
        return s;
    }

    void grow() {
        std::vector<uint64_t> keys(2 * keys_.size(), kFree);
        std::vector<uint32_t> ids(keys.size());
        keys.swap(keys_), ids.swap(ids_);
        for (std::size_t i = 0; i < keys.size(); ++i)
            if (keys[i] != kFree) {
                const std::size_t s = slot(keys[i]);
                keys_[s] = keys[i], ids_[s] = ids[i];
            }
    }

    std::vector<uint64_t> keys_;
    std::vector<uint32_t> ids_;
    uint32_t count_ = 0;
};

}  // namespace cpc::bake
