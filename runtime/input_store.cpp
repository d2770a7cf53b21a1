#include "runtime/input_store.h"

#include "model/errors.h"

namespace kneecosim {

bool InputStore::Insert(const Sample& sample) {
  return samples_.emplace(InputKey{RoleOf(sample), StepOf(sample)}, sample).second;
}

bool InputStore::ContainsAll(std::span<const InputKey> keys) const {
  return !FirstMissing(keys).has_value();
}

std::optional<InputKey> InputStore::FirstMissing(std::span<const InputKey> keys) const {
  for (const InputKey& key : keys) {
    if (!samples_.contains(key)) return key;
  }
  return std::nullopt;
}

const Sample& InputStore::Get(InputKey key) const {
  const auto it = samples_.find(key);
  if (it == samples_.end()) throw ProtocolError("missing input: " + DescribeKey(key));
  return it->second;
}

const LegState& InputStore::Leg(Role role, std::int64_t step) const {
  const auto* leg = std::get_if<LegState>(&Get({role, step}));
  if (leg == nullptr) throw ProtocolError("input " + DescribeKey({role, step}) + " is not a leg");
  return *leg;
}

const CrankState& InputStore::Crank(std::int64_t step) const {
  const auto* crank = std::get_if<CrankState>(&Get({Role::kCrank, step}));
  if (crank == nullptr)
    throw ProtocolError("input " + DescribeKey({Role::kCrank, step}) + " is not a crank");
  return *crank;
}

void InputStore::DiscardBefore(std::int64_t step) {
  for (auto it = samples_.begin(); it != samples_.end();) {
    it = it->first.step < step ? samples_.erase(it) : std::next(it);
  }
}

std::string DescribeKey(InputKey key) {
  return RoleName(key.role) + " step " + std::to_string(key.step);
}

}  // namespace kneecosim
