#pragma once
/// @file
/// Samples received by one participant (or the recorder), keyed by (role, step).

#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "runtime/messages.h"

namespace kneecosim {

/// A sample store indexed by (role, step). A second sample for the same key is ignored: the first
/// one wins, and a duplicate with different content is reported as a protocol error.
class InputStore {
 public:
  /// Adds a sample; returns false if that (role, step) was already present.
  bool Insert(const Sample& sample);

  bool Contains(InputKey key) const { return samples_.contains(key); }
  /// True when every key is present.
  bool ContainsAll(std::span<const InputKey> keys) const;
  /// The first key of `keys` that is missing, if any.
  std::optional<InputKey> FirstMissing(std::span<const InputKey> keys) const;

  /// Throws ProtocolError naming the key if it is missing or of the wrong kind.
  const LegState& Leg(Role role, std::int64_t step) const;
  const CrankState& Crank(std::int64_t step) const;

  /// Drops every sample stamped before `step` (they can no longer be needed).
  void DiscardBefore(std::int64_t step);

  std::size_t size() const { return samples_.size(); }

 private:
  const Sample& Get(InputKey key) const;
  std::map<InputKey, Sample> samples_;
};

/// "left_leg step 12".
std::string DescribeKey(InputKey key);

}  // namespace kneecosim
