#include "runtime/lockstep.h"

#include <fmt/format.h>

#include <algorithm>

#include "model/errors.h"

namespace kneecosim {

namespace {

void RequireInputs(const InputStore& store, const Participant& participant,
                   std::span<const InputKey> keys, std::int64_t step) {
  if (const auto missing = store.FirstMissing(keys)) {
    throw ProtocolError(RoleName(participant.role()) + " cannot take step " + std::to_string(step) +
                        ": missing " + DescribeKey(*missing));
  }
}

}  // namespace

SteppingStats RunInProcessCosim(const Scenario& scenario,
                                std::vector<std::unique_ptr<Participant>> participants,
                                const RowSink& sink, const ProgressCallback& progress) {
  InputStore store;
  TrajectoryAssembler assembler(scenario, sink);
  const auto publish = [&](const std::vector<Sample>& samples) {
    for (const Sample& sample : samples) {
      store.Insert(sample);
      assembler.Add(sample);
    }
  };

  // Initialise in dependency order: each participant as soon as its initial inputs are in.
  std::vector<Participant*> waiting;
  for (auto& participant : participants) waiting.push_back(participant.get());
  while (!waiting.empty()) {
    const auto ready = std::find_if(waiting.begin(), waiting.end(), [&](Participant* p) {
      return store.ContainsAll(p->InitialInputs());
    });
    if (ready == waiting.end()) {
      RequireInputs(store, *waiting.front(), waiting.front()->InitialInputs(), -1);
    }
    publish((*ready)->Initialize(store));
    waiting.erase(ready);
  }

  const std::int64_t step_count = scenario.StepCount();
  const std::int64_t keep_steps = scenario.DelaySteps() + 2;
  const auto start = std::chrono::steady_clock::now();
  for (std::int64_t step = 0; step < step_count; ++step) {
    for (auto& participant : participants) {
      const std::vector<InputKey> keys = participant->RequiredInputs(step);
      RequireInputs(store, *participant, keys, step);
      try {
        publish(participant->Step(step, store));
      } catch (const SolverError& error) {
        throw SolverError(fmt::format("{} (step {})", error.what(), step));
      }
    }
    store.DiscardBefore(step - keep_steps);
    if (progress && (step + 1) % 256 == 0) progress(step + 1);
  }
  const std::chrono::duration<double> elapsed = std::chrono::steady_clock::now() - start;
  if (progress) progress(step_count);
  return {step_count, elapsed.count()};
}

}  // namespace kneecosim
