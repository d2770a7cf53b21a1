#include "runtime/lockstep.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <thread>

#include "model/errors.h"

namespace kneecosim {

std::int64_t PaceGranularity(const Scenario& scenario) {
  return std::max<std::int64_t>(scenario.WindowSteps(), 64);
}

std::int64_t PacedGrant(const Scenario& scenario, double pace, double elapsed_s) {
  if (pace <= 0.0) return scenario.StepCount();
  const std::int64_t granularity = PaceGranularity(scenario);
  const double steps = std::floor(elapsed_s * pace / scenario.cosim.step_s / granularity);
  return std::min(static_cast<std::int64_t>(steps) * granularity, scenario.StepCount());
}

double PacedWallTime(const Scenario& scenario, double pace, std::int64_t steps) {
  return static_cast<double>(steps) * scenario.cosim.step_s / pace;
}

std::chrono::steady_clock::time_point PacedDeadline(std::chrono::steady_clock::time_point start,
                                                    double seconds) {
  constexpr double kYear_s = 365.25 * 24 * 3600;
  return start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                     std::chrono::duration<double>(std::clamp(seconds, 0.0, kYear_s)));
}

SteppingStats RunInProcessCosim(const Scenario& scenario,
                                std::vector<std::unique_ptr<Participant>> participants,
                                const RowSink& sink, const ProgressCallback& progress,
                                double pace) {
  return RunInProcessCosim(scenario, std::move(participants),
                           StepIo{sink, progress, {}, nullptr, {}}, pace);
}

SteppingStats RunInProcessCosim(const Scenario& scenario,
                                std::vector<std::unique_ptr<Participant>> participants,
                                const StepIo& io, double pace) {
  const ProgressCallback& progress = io.progress;
  const CouplingPlan plan(scenario);
  struct Node {
    Participant* participant;
    std::unique_ptr<WaveformStore> store;
    std::unique_ptr<ParticipantDriver> driver;
    std::vector<Role> heard;
  };
  std::vector<Node> nodes;
  for (auto& participant : participants) {
    Node node{participant.get(), std::make_unique<WaveformStore>(scenario, plan), nullptr,
              plan.HeardRoles(participant->role())};
    node.driver = std::make_unique<ParticipantDriver>(*participant, scenario, plan, *node.store);
    if (io.resume != nullptr) {
      node.store->Reset(io.resume->point);
      node.driver->RestartAt(io.resume->point.window);
    }
    nodes.push_back(std::move(node));
  }
  WindowRecorder recorder(scenario, plan, io.sink, io.checkpoint, io.resume);

  const std::int64_t step_count = scenario.StepCount();
  const std::int64_t last_step = step_count - 1;
  const std::int64_t first = io.resume != nullptr ? io.resume->point.step : 0;
  const auto start = std::chrono::steady_clock::now();
  std::int64_t reported = -1;
  // As over DDS, participants may run at most `lead` steps ahead of the last complete row: an
  // uncoupled participant would otherwise integrate the whole run before the first row is
  // written (memory, progress and signals all wait for rows).
  const std::int64_t lead = std::max<std::int64_t>(256, 3 * scenario.WindowSteps());
  try {
    while (true) {
      const double elapsed =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const std::int64_t paced =
          std::min(first + PacedGrant(scenario, pace, elapsed) - 1, last_step);
      const std::int64_t granted = std::min(paced, recorder.next_row() - 1 + lead);
      bool progressed = false;
      for (Node& node : nodes) {
        for (const Waveform& waveform : node.driver->Advance(granted)) {
          progressed = true;
          for (Node& other : nodes) {
            if (&other == &node) continue;
            if (std::find(other.heard.begin(), other.heard.end(), waveform.role) !=
                other.heard.end()) {
              other.store->Insert(waveform);
            }
          }
          recorder.Add(waveform);
        }
      }
      if (progress && (recorder.next_row() - reported >= 256 || recorder.done())) {
        reported = recorder.next_row();
        progress({std::max<std::int64_t>(recorder.next_row() - 1, 0), recorder.window(),
                  recorder.iteration()});
      }
      const bool all_done =
          std::all_of(nodes.begin(), nodes.end(), [](const Node& n) { return n.driver->done(); });
      if (all_done && recorder.done()) break;
      if (!progressed) {
        if (paced < last_step && granted == paced) {
          // Paced: wait for the next step's wall time.
          const double next_s =
              PacedWallTime(scenario, pace, granted + 1 - first + PaceGranularity(scenario));
          const auto deadline = PacedDeadline(start, next_s);
          if (io.pace_wait) {
            io.pace_wait(deadline);
          } else {
            std::this_thread::sleep_until(deadline);
          }
          continue;
        }
        std::vector<std::string> waiting;
        for (const Node& node : nodes) {
          if (!node.driver->done()) {
            waiting.push_back(fmt::format("{} waits for {}", RoleName(node.participant->role()),
                                          node.driver->Waiting(granted)));
          }
        }
        throw ProtocolError(fmt::format("in-process run stalled: {}; {}", fmt::join(waiting, "; "),
                                        recorder.Missing()));
      }
    }
  } catch (...) {
    recorder.FinalCheckpoint();  // kneecosim resume goes on from the newest restart point
    throw;
  }
  const std::chrono::duration<double> elapsed = std::chrono::steady_clock::now() - start;
  return {step_count, elapsed.count(), recorder.stats(), first};
}

}  // namespace kneecosim
