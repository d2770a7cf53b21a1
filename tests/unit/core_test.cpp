// The transport-free core on its own: the waveform store (insert, duplicates, late and lost
// samples, decisions), the window driver (each scheme, restart at a window), the recorder (rows
// only from converged windows, checkpoints), the orchestrator's loop (lead, regrant, stall,
// timeout, replacement) over a scripted endpoint, and the in-process bus (a participant's error,
// a stall named at once).

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "model/errors.h"
#include "orchestrator/participants.h"
#include "runtime/inprocess_bus.h"
#include "runtime/lockstep.h"
#include "runtime/orchestrator_loop.h"
#include "runtime/roster.h"
#include "runtime/waveform.h"
#include "runtime/window_driver.h"

namespace kneecosim {
namespace {

/// The paper's equations, 0.5 s: nobody iterates (the crank is not coupled, W = tau / h).
Scenario Paper() {
  Scenario s;
  s.name = "paper";
  s.cosim.t_end_s = 0.5;
  return s;
}

/// Pedaling-like: the knees and the crank read each other, so every window is iterated.
Scenario Coupled(int max_iterations = 30) {
  Scenario s = Paper();
  s.name = "coupled";
  s.crank.cleat_stiffness = 10;
  s.crank.cleat_damping = 1;
  s.cosim.max_iterations = max_iterations;
  return s;
}

Sample SampleOf(Role role, std::int64_t step, double value) {
  if (role == Role::kCrank) {
    CrankState c;
    c.step = step;
    c.theta_rad = value;
    return c;
  }
  LegState l;
  l.role = role;
  l.step = step;
  l.q_rad = value;
  return l;
}

/// A waveform of `role` over `window` whose every sample holds `value`.
Waveform WaveformOf(const Scenario& s, Role role, std::int64_t window, int iteration,
                    double residual, double value) {
  Waveform w{role, window, iteration, residual, {}};
  if (window < 0) {
    w.points.push_back(SampleOf(role, 0, value));
    return w;
  }
  const WindowSpan span = WindowAt(s, window);
  for (std::int64_t step = span.first_step + 1; step <= span.last_step; ++step) {
    w.points.push_back(SampleOf(role, step, value));
  }
  return w;
}

double ValueOf(const Sample& sample) {
  return std::holds_alternative<CrankState>(sample) ? std::get<CrankState>(sample).theta_rad
                                                    : std::get<LegState>(sample).q_rad;
}

// ---- WaveformStore

TEST(WaveformStore, ADuplicateIsRefusedAndChangesNothing) {
  const Scenario s = Coupled();
  const CouplingPlan plan(s);
  WaveformStore store(s, plan);
  EXPECT_TRUE(store.Insert(WaveformOf(s, Role::kCrank, 0, 1, 1.0, 7.0)));
  EXPECT_FALSE(store.Insert(WaveformOf(s, Role::kCrank, 0, 1, 0.0, 8.0)));
  EXPECT_EQ(ValueOf(store.Find(Role::kCrank, 0, 1)->points.front()), 7.0);
}

TEST(WaveformStore, ARoleNobodyIteratesIsConvergedOnArrival) {
  const Scenario s = Paper();
  const CouplingPlan plan(s);
  WaveformStore store(s, plan);
  EXPECT_EQ(store.Converged(Role::kLeftLeg, 50), nullptr);
  store.Insert(WaveformOf(s, Role::kLeftLeg, 0, 1, 0.0, 3.0));
  ASSERT_NE(store.Converged(Role::kLeftLeg, 50), nullptr);
  EXPECT_EQ(ValueOf(*store.Converged(Role::kLeftLeg, 50)), 3.0);
  EXPECT_EQ(store.Decide(0).state, WindowDecision::State::kConverged);
}

TEST(WaveformStore, AWindowConvergesAtTheFirstIterationWhoseResidualsAreAllWithinTolerance) {
  const Scenario s = Coupled();
  const CouplingPlan plan(s);
  ASSERT_TRUE(plan.Iterates(Role::kLeftLeg) && plan.Iterates(Role::kCrank));
  WaveformStore store(s, plan);
  for (const Role role : kAllRoles) store.Insert(WaveformOf(s, role, 0, 1, 1e-3, 1.0));
  EXPECT_EQ(store.Decide(0).state, WindowDecision::State::kPending);
  EXPECT_EQ(store.Decide(0).iteration, 2);
  EXPECT_EQ(store.Converged(Role::kLeftLeg, 10), nullptr);  // nothing converged yet
  // Iteration 2: two roles within tolerance, the third one not yet in (lost or late).
  store.Insert(WaveformOf(s, Role::kLeftLeg, 0, 2, 1e-12, 2.0));
  store.Insert(WaveformOf(s, Role::kCrank, 0, 2, 1e-12, 2.0));
  EXPECT_EQ(store.Decide(0).state, WindowDecision::State::kPending);
  EXPECT_EQ(store.Decide(0).iteration, 2);
  store.Insert(WaveformOf(s, Role::kRightLeg, 0, 2, 1e-12, 2.0));
  const WindowDecision decision = store.Decide(0);
  EXPECT_EQ(decision.state, WindowDecision::State::kConverged);
  EXPECT_EQ(decision.iteration, 2);
  EXPECT_EQ(store.settled_windows(), 1);
  EXPECT_EQ(store.ConvergedIteration(0), 2);
  // The converged samples are those of the converged iteration.
  EXPECT_EQ(ValueOf(*store.Converged(Role::kRightLeg, 100)), 2.0);
}

TEST(WaveformStore, ALateWindowWaitsForTheOneBeforeIt) {
  const Scenario s = Coupled();
  const CouplingPlan plan(s);
  WaveformStore store(s, plan);
  for (const Role role : kAllRoles) store.Insert(WaveformOf(s, role, 1, 1, 0.0, 5.0));
  EXPECT_EQ(store.settled_windows(), 0);  // window 0 is not decided: window 1 cannot settle
  EXPECT_EQ(store.Converged(Role::kCrank, 150), nullptr);
  for (const Role role : kAllRoles) store.Insert(WaveformOf(s, role, 0, 1, 0.0, 4.0));
  EXPECT_EQ(store.settled_windows(), 2);
  EXPECT_EQ(ValueOf(*store.Converged(Role::kCrank, 150)), 5.0);
  EXPECT_EQ(ValueOf(*store.Converged(Role::kCrank, 50)), 4.0);
}

TEST(WaveformStore, AWindowFailsAfterMaxIterationsAndSaysWhy) {
  const Scenario s = Coupled(2);
  const CouplingPlan plan(s);
  WaveformStore store(s, plan);
  for (const int iteration : {1, 2}) {
    for (const Role role : kAllRoles) store.Insert(WaveformOf(s, role, 0, iteration, 0.5, 1.0));
  }
  EXPECT_EQ(store.Decide(0).state, WindowDecision::State::kFailed);
  try {
    store.ThrowIfFailed(0);
    FAIL() << "no ConvergenceError";
  } catch (const ConvergenceError& error) {
    EXPECT_NE(std::string(error.what()).find("window 0"), std::string::npos) << error.what();
    EXPECT_NE(std::string(error.what()).find("did not converge in 2 iterations"), std::string::npos)
        << error.what();
  }
}

TEST(WaveformStore, DiscardedSamplesAreGoneAndAResetStoreHoldsTheRestartPoint) {
  const Scenario s = Paper();
  const CouplingPlan plan(s);
  WaveformStore store(s, plan);
  for (const Role role : kAllRoles) {
    store.Insert(WaveformOf(s, role, -1, 0, 0.0, 0.5));
    for (std::int64_t window = 0; window < 3; ++window) {
      store.Insert(WaveformOf(s, role, window, 1, 0.0, double(window)));
    }
  }
  const RestartPoint point = store.Collect(2);
  EXPECT_EQ(point.window, 2);
  EXPECT_EQ(point.step, 200);
  store.DiscardBefore(150, 1);
  EXPECT_EQ(store.Converged(Role::kLeftLeg, 149), nullptr);
  EXPECT_NE(store.Converged(Role::kLeftLeg, 150), nullptr);

  WaveformStore restarted(s, plan);
  restarted.Reset(point);
  EXPECT_EQ(restarted.settled_windows(), 2);
  ASSERT_NE(restarted.Converged(Role::kCrank, 200), nullptr);
  EXPECT_EQ(ValueOf(*restarted.Converged(Role::kCrank, 200)), 1.0);
  EXPECT_EQ(restarted.Converged(Role::kCrank, 201), nullptr);
}

// ---- ParticipantDriver

TEST(ParticipantDriver, StepsNoFurtherThanTheGrantAndSaysWhatItWaitsFor) {
  const Scenario s = Paper();
  const CouplingPlan plan(s);
  WaveformStore store(s, plan);
  auto left = MakeParticipant(Role::kLeftLeg, s);
  ParticipantDriver driver(*left, s, plan, store);
  EXPECT_TRUE(driver.Advance(-2).empty());
  EXPECT_EQ(driver.Waiting(-2), "the orchestrator's first grant");
  const std::vector<Waveform> initial = driver.Advance(-1);
  ASSERT_EQ(initial.size(), 1u);
  EXPECT_EQ(initial[0].window, -1);
  EXPECT_NE(driver.Waiting(98).find("the orchestrator's grant of step 99"), std::string::npos)
      << driver.Waiting(98);
  const std::vector<Waveform> two = driver.Advance(199);
  ASSERT_EQ(two.size(), 2u);  // windows 0 and 1, one iteration each: nobody iterates
  EXPECT_EQ(two[1].window, 1);
  EXPECT_EQ(two[1].iteration, 1);
  EXPECT_EQ(driver.window(), 2);
}

TEST(ParticipantDriver, AnIteratingParticipantWaitsForTheOthersWaveforms) {
  const Scenario s = Coupled();
  const CouplingPlan plan(s);
  WaveformStore store(s, plan);
  auto left = MakeParticipant(Role::kLeftLeg, s);
  auto crank = MakeParticipant(Role::kCrank, s);
  ParticipantDriver driver(*left, s, plan, store);
  driver.Advance(-1);
  // Window 0's guess needs the crank's sample at its start.
  EXPECT_TRUE(driver.Advance(s.StepCount() - 1).empty());
  EXPECT_NE(driver.Waiting(s.StepCount() - 1).find("the crank's converged sample of step 0"),
            std::string::npos);
  store.Insert(Waveform{Role::kCrank, -1, 0, 0.0, crank->Initialize(store)});
  const std::vector<Waveform> first = driver.Advance(s.StepCount() - 1);
  ASSERT_EQ(first.size(), 1u);
  EXPECT_EQ(first[0].iteration, 1);
  EXPECT_GT(first[0].residual, 0.0);
  EXPECT_NE(driver.Waiting(s.StepCount() - 1).find("iteration 2"), std::string::npos)
      << driver.Waiting(s.StepCount() - 1);
}

TEST(ParticipantDriver, JacobiTakesOneIterationPerStep) {
  Scenario s = Coupled();
  s.cosim.scheme = CosimScheme::kJacobi;
  const CouplingPlan plan(s);
  WaveformStore store(s, plan);
  auto left = MakeParticipant(Role::kLeftLeg, s);
  auto right = MakeParticipant(Role::kRightLeg, s);
  auto crank = MakeParticipant(Role::kCrank, s);
  ParticipantDriver driver(*crank, s, plan, store);
  for (Participant* p : {left.get(), right.get()}) {
    store.Insert(Waveform{p->role(), -1, 0, 0.0, p->Initialize(store)});
  }
  // Step k reads the knees' samples k: the crank goes one step, then waits.
  const std::vector<Waveform> published = driver.Advance(s.StepCount() - 1);
  ASSERT_EQ(published.size(), 2u);  // the initial waveform and step 1
  EXPECT_EQ(published[1].window, 0);
  EXPECT_EQ(published[1].points.size(), 1u);
  EXPECT_EQ(driver.window(), 1);
}

TEST(ParticipantDriver, RestartAtAWindowGivesTheBitsOfTheRunThatNeverStopped) {
  const Scenario s = Paper();
  const CouplingPlan plan(s);
  WaveformStore store(s, plan);
  auto left = MakeParticipant(Role::kLeftLeg, s);
  ParticipantDriver driver(*left, s, plan, store);
  driver.Advance(-1);
  ASSERT_EQ(driver.Advance(299).size(), 3u);  // windows 0 to 2
  // The restart point at window 3: the participant's own converged samples there.
  RestartPoint point{3, 300, {}};
  for (std::int64_t step = 300 - s.DelaySteps() - 2; step <= 300; ++step) {
    point.samples.push_back(*store.Converged(Role::kLeftLeg, step));
  }
  const std::vector<Waveform> run = driver.Advance(s.StepCount() - 1);  // windows 3 and 4
  ASSERT_EQ(run.size(), 2u);
  WaveformStore fresh(s, plan);
  fresh.Reset(point);
  auto again = MakeParticipant(Role::kLeftLeg, s);
  ParticipantDriver restarted(*again, s, plan, fresh);
  restarted.RestartAt(3);
  const std::vector<Waveform> rest = restarted.Advance(s.StepCount() - 1);
  ASSERT_EQ(rest.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    ASSERT_EQ(rest[i].points.size(), run[i].points.size());
    for (std::size_t j = 0; j < rest[i].points.size(); ++j) {
      const auto& a = std::get<LegState>(rest[i].points[j]);
      const auto& b = std::get<LegState>(run[i].points[j]);
      EXPECT_EQ(a.q_rad, b.q_rad);
      EXPECT_EQ(a.qdot_rad_s, b.qdot_rad_s);
    }
  }
}

// ---- WindowRecorder

TEST(WindowRecorder, RowsComeOnlyFromConvergedWindowsAndRestartPointsArePassed) {
  Scenario s = Coupled();
  s.cosim.checkpoint_every = 100;
  const CouplingPlan plan(s);
  std::map<std::int64_t, double> rows;  // step -> left q
  std::vector<std::int64_t> checkpoints;
  std::optional<RecorderCheckpoint> taken;
  WindowRecorder recorder(
      s, plan, [&](std::int64_t step, const TrajectoryRow& row) { rows[step] = row.left_q; },
      [&](std::int64_t step, const std::function<RecorderCheckpoint()>& take, bool) {
        checkpoints.push_back(step);
        taken = take();
      });
  for (const Role role : kAllRoles) recorder.Add(WaveformOf(s, role, -1, 0, 0.0, 0.25));
  EXPECT_EQ(rows.size(), 1u);  // row 0 from the initial waveforms
  for (const Role role : kAllRoles) recorder.Add(WaveformOf(s, role, 0, 1, 1e-3, 1.0));
  EXPECT_EQ(rows.size(), 1u);  // iteration 1 did not converge: no row of window 0
  for (const Role role : kAllRoles) recorder.Add(WaveformOf(s, role, 0, 2, 0.0, 2.0));
  EXPECT_EQ(recorder.next_row(), 101);
  EXPECT_EQ(rows.at(1), 2.0);
  EXPECT_EQ(rows.at(100), 2.0);
  ASSERT_EQ(checkpoints, std::vector<std::int64_t>{100});
  ASSERT_TRUE(taken);
  EXPECT_EQ(taken->point.window, 1);
  EXPECT_EQ(taken->point.step, 100);
  EXPECT_EQ(taken->stats.windows, 1);
  EXPECT_EQ(taken->stats.iterations, 2);
  EXPECT_EQ(recorder.stats().max_iterations, 2);
}

TEST(WindowRecorder, AFailedWindowThrows) {
  const Scenario s = Coupled(1);
  const CouplingPlan plan(s);
  WindowRecorder recorder(s, plan, [](std::int64_t, const TrajectoryRow&) {});
  for (const Role role : kAllRoles) recorder.Add(WaveformOf(s, role, -1, 0, 0.0, 0.25));
  recorder.Add(WaveformOf(s, Role::kLeftLeg, 0, 1, 1.0, 1.0));
  recorder.Add(WaveformOf(s, Role::kRightLeg, 0, 1, 1.0, 1.0));
  EXPECT_THROW(recorder.Add(WaveformOf(s, Role::kCrank, 0, 1, 1.0, 1.0)), ConvergenceError);
}

// ---- The orchestrator's loop over a scripted endpoint

/// An endpoint that delivers the waveforms a real run of `scenario` publishes, `per_wake` at a
/// time, and then what `after` says.
class ScriptedEndpoint final : public OrchestratorEndpoint {
 public:
  explicit ScriptedEndpoint(std::vector<Waveform> script, EndpointWake after)
      : script_(std::move(script)), after_(after) {}
  void Grant(std::int64_t until_step) override { grants.push_back(until_step); }
  void Rollback(const RestartPoint& point) override { rollbacks.push_back(point.step); }
  EndpointWake Await(std::vector<Waveform>& arrived, std::chrono::steady_clock::time_point wake_at,
                     std::int64_t) override {
    if (next_ < script_.size()) {
      arrived.push_back(script_[next_++]);
      return EndpointWake::kChanged;
    }
    if (after_ == EndpointWake::kDeadline) std::this_thread::sleep_until(wake_at);  // the clock
    return after_;
  }
  std::vector<Role> Lost(std::int64_t) override {
    if (lose_after_ > 0 && next_ == lose_after_) {
      lose_after_ = 0;
      return {Role::kCrank};
    }
    return {};
  }
  void Replace(std::vector<Role> lost, const RecorderCheckpoint* checkpoint,
               std::int64_t) override {
    replaced.push_back(lost.front());
    replaced_at.push_back(checkpoint != nullptr ? checkpoint->point.step : -1);
    next_ = restart_from_;
  }
  std::string Waiting() const override { return "the fake waits for nothing"; }
  void Finish() override { finished = true; }

  void LoseAfter(std::size_t delivered, std::size_t restart_from) {
    lose_after_ = delivered;
    restart_from_ = restart_from;
  }

  std::vector<std::int64_t> grants, rollbacks, replaced_at;
  std::vector<Role> replaced;
  bool finished = false;

 private:
  std::vector<Waveform> script_;
  EndpointWake after_;
  std::size_t next_ = 0;
  std::size_t lose_after_ = 0, restart_from_ = 0;
};

/// The participants of `s`, each driver advanced in turn, each with its own store, every
/// waveform handed to the others' stores: no bus, no thread. Returns every waveform published,
/// in order; `record` (if set) gets each as well.
std::vector<Waveform> SerialRun(const Scenario& s, WindowRecorder* record = nullptr) {
  const CouplingPlan plan(s);
  std::vector<std::unique_ptr<Participant>> participants = MakeParticipants(s);
  std::vector<std::unique_ptr<WaveformStore>> stores;
  std::vector<std::unique_ptr<ParticipantDriver>> drivers;
  for (auto& p : participants) {
    stores.push_back(std::make_unique<WaveformStore>(s, plan));
    drivers.push_back(std::make_unique<ParticipantDriver>(*p, s, plan, *stores.back()));
  }
  std::vector<Waveform> all;
  for (bool more = true; more;) {
    more = false;
    for (std::size_t i = 0; i < drivers.size(); ++i) {
      for (const Waveform& w : drivers[i]->Advance(s.StepCount() - 1)) {
        more = true;
        for (std::size_t j = 0; j < drivers.size(); ++j) {
          if (j != i) stores[j]->Insert(w);
        }
        if (record != nullptr) record->Add(w);
        all.push_back(w);
      }
    }
  }
  return all;
}

/// Every waveform of the paper scenario, the initial ones first, then window by window.
std::vector<Waveform> PaperWaveforms(const Scenario& s) {
  std::vector<Waveform> all = SerialRun(s);
  std::stable_sort(all.begin(), all.end(),
                   [](const Waveform& a, const Waveform& b) { return a.window < b.window; });
  return all;
}

TEST(RunOrchestrator, GrantsALeadOfThreeWindowsAndRecordsEveryRow) {
  const Scenario s = Paper();
  ScriptedEndpoint endpoint(PaperWaveforms(s), EndpointWake::kIdle);
  std::int64_t rows = 0;
  const SteppingStats stats = RunOrchestrator(
      s, endpoint, StepIo{[&](std::int64_t, const TrajectoryRow&) { ++rows; }, {}, {}, nullptr, {}},
      OrchestratorRules{});
  EXPECT_EQ(rows, s.StepCount() + 1);
  EXPECT_EQ(stats.steps, s.StepCount());
  ASSERT_GE(endpoint.grants.size(), 2u);
  EXPECT_EQ(endpoint.grants.front(), GrantLead(s, kDefaultGrantLead) - 1);  // 3 W = 300 steps
  EXPECT_EQ(endpoint.grants.back(), s.StepCount());  // the run is complete: leave
  EXPECT_TRUE(endpoint.finished);
}

TEST(RunOrchestrator, AnIdleTransportIsAStallNamedAtOnce) {
  const Scenario s = Paper();
  std::vector<Waveform> script = PaperWaveforms(s);
  script.resize(5);  // the initial waveforms and a little: then nothing comes
  ScriptedEndpoint endpoint(script, EndpointWake::kIdle);
  try {
    RunOrchestrator(s, endpoint,
                    StepIo{[](std::int64_t, const TrajectoryRow&) {}, {}, {}, nullptr, {}},
                    OrchestratorRules{});
    FAIL() << "no stall";
  } catch (const ProtocolError& error) {
    const std::string what = error.what();
    EXPECT_NE(what.find("in-process run stalled: the fake waits for nothing"), std::string::npos)
        << what;
    EXPECT_NE(what.find("lacks the converged sample"), std::string::npos) << what;
  }
}

TEST(RunOrchestrator, SilenceForTheStepTimeoutFailsTheRun) {
  const Scenario s = Paper();
  ScriptedEndpoint endpoint({}, EndpointWake::kDeadline);
  OrchestratorRules rules;
  rules.step_timeout_s = 0.05;
  rules.run_name = "run test-1";
  const auto start = std::chrono::steady_clock::now();
  try {
    RunOrchestrator(s, endpoint,
                    StepIo{[](std::int64_t, const TrajectoryRow&) {}, {}, {}, nullptr, {}}, rules);
    FAIL() << "no timeout";
  } catch (const ProtocolError& error) {
    EXPECT_NE(std::string(error.what()).find("no progress for 0.05 s in run test-1"),
              std::string::npos)
        << error.what();
  }
  EXPECT_GE(std::chrono::steady_clock::now() - start, std::chrono::milliseconds(50));
}

TEST(RunOrchestrator, ALostParticipantIsReplacedFromTheNewestRestartPoint) {
  const Scenario s = Paper();
  const std::vector<Waveform> script = PaperWaveforms(s);
  ScriptedEndpoint endpoint(script, EndpointWake::kIdle);
  // Lost after window 1 is in (3 initial + 3 x 2 windows): rolled back to step 200, where the
  // script goes on with window 2.
  endpoint.LoseAfter(9, 9);
  std::map<std::int64_t, int> rows;
  RunOrchestrator(
      s, endpoint,
      StepIo{[&](std::int64_t step, const TrajectoryRow&) { ++rows[step]; }, {}, {}, nullptr, {}},
      OrchestratorRules{});
  ASSERT_EQ(endpoint.replaced, std::vector<Role>{Role::kCrank});
  EXPECT_EQ(endpoint.replaced_at, std::vector<std::int64_t>{200});
  EXPECT_EQ(rows.size(), static_cast<std::size_t>(s.StepCount() + 1));
  EXPECT_EQ(rows.at(200), 1);  // the restart point's row is not sent again
}

// ---- The roster

TEST(Roster, OneProcessPerRoleOfThisBuildAndAReplacementWithinTheBudget) {
  using Kind = RosterAnswer::Kind;
  const auto now = std::chrono::steady_clock::now();
  const std::chrono::milliseconds grace(2500);
  Roster roster("r1", 3, "build-a", 1, grace);
  EXPECT_EQ(roster.Answer({Role::kLeftLeg, "h", 1, 3, "build-a"}, RosterPhase::kJoining, now).kind,
            Kind::kAccepted);
  EXPECT_EQ(roster.Answer({Role::kLeftLeg, "h", 1, 3, "build-a"}, RosterPhase::kJoining, now).kind,
            Kind::kAcceptedAgain);
  const RosterAnswer other_build =
      roster.Answer({Role::kCrank, "h", 2, 3, "build-b"}, RosterPhase::kJoining, now);
  EXPECT_EQ(other_build.kind, Kind::kRefused);
  EXPECT_NE(other_build.failure.find("crank (h pid 2) speaks protocol 3 (build build-b)"),
            std::string::npos)
      << other_build.failure;
  const RosterAnswer twice =
      roster.Answer({Role::kLeftLeg, "h", 9, 3, "build-a"}, RosterPhase::kJoining, now);
  EXPECT_EQ(twice.kind, Kind::kRefused);
  EXPECT_EQ(twice.failure,
            "two left_leg participants for run r1: h pid 1 and h pid 9; exactly one per role; the "
            "run does not start");
  EXPECT_EQ(roster.Missing(), (std::vector<Role>{Role::kRightLeg, Role::kCrank}));
  // During the run a second process waits out the grace (it may be a replacement), then is
  // refused and the run goes on.
  EXPECT_EQ(roster.Answer({Role::kLeftLeg, "h", 9, 3, "build-a"}, RosterPhase::kStepping, now).kind,
            Kind::kNotYet);
  const RosterAnswer late =
      roster.Answer({Role::kLeftLeg, "h", 9, 3, "build-a"}, RosterPhase::kStepping, now + grace);
  EXPECT_EQ(late.kind, Kind::kRefused);
  EXPECT_TRUE(late.failure.empty());
  EXPECT_NE(late.reason.find("the run goes on with the first"), std::string::npos);
  // One restart: the first loss is replaced, the second is not.
  EXPECT_EQ(roster.Lose(Role::kLeftLeg, "lost left_leg").pid, 1);
  EXPECT_EQ(
      roster.Answer({Role::kLeftLeg, "h", 9, 3, "build-a"}, RosterPhase::kRejoining, now).kind,
      Kind::kAccepted);
  try {
    roster.Lose(Role::kLeftLeg, "lost left_leg again");
    FAIL() << "a second restart";
  } catch (const ProtocolError& error) {
    EXPECT_EQ(std::string(error.what()),
              "lost left_leg again; it was not replaced: 1 of 1 restarts used (--restarts); run "
              "r1 stopped");
  }
}

// ---- The in-process bus

/// A participant that fails in window `fail_at`, or asks for an input that never comes.
class Faulty final : public Participant {
 public:
  Faulty(std::unique_ptr<Participant> inner, std::int64_t fail_at, bool starve)
      : inner_(std::move(inner)), fail_at_(fail_at), starve_(starve) {}
  Role role() const override { return inner_->role(); }
  std::vector<SampleKey> InitialInputs() const override {
    if (starve_) return {{Role::kCrank, 5}};
    return inner_->InitialInputs();
  }
  std::vector<Sample> Initialize(const WaveformStore& inputs) override {
    return inner_->Initialize(inputs);
  }
  std::vector<SampleKey> ConvergedInputs(const WindowSpan& span) const override {
    return inner_->ConvergedInputs(span);
  }
  std::vector<Sample> Integrate(const WindowInputs& inputs) override {
    if (inputs.span().index == fail_at_) throw SolverError("the faulty participant gives up");
    return inner_->Integrate(inputs);
  }

 private:
  std::unique_ptr<Participant> inner_;
  std::int64_t fail_at_;
  bool starve_;
};

TEST(InProcessBus, AParticipantsErrorEndsTheRun) {
  const Scenario s = Paper();
  std::vector<std::unique_ptr<Participant>> participants = MakeParticipants(s);
  participants[2] = std::make_unique<Faulty>(std::move(participants[2]), 2, false);
  try {
    RunInProcessCosim(s, std::move(participants), [](std::int64_t, const TrajectoryRow&) {});
    FAIL() << "no error";
  } catch (const SolverError& error) {
    EXPECT_NE(std::string(error.what())
                  .find("the faulty participant gives up (iteration 1 of "
                        "window 2"),
              std::string::npos)
        << error.what();
  }
}

TEST(InProcessBus, AParticipantThatCanNeverGoOnIsAStallNamingIt) {
  const Scenario s = Paper();
  std::vector<std::unique_ptr<Participant>> participants = MakeParticipants(s);
  participants[0] = std::make_unique<Faulty>(std::move(participants[0]), -5, true);
  const auto start = std::chrono::steady_clock::now();
  try {
    RunInProcessCosim(s, std::move(participants), [](std::int64_t, const TrajectoryRow&) {});
    FAIL() << "no stall";
  } catch (const ProtocolError& error) {
    EXPECT_NE(
        std::string(error.what())
            .find(
                "in-process run stalled: left_leg waits for the crank's initial sample of step 5"),
        std::string::npos)
        << error.what();
  }
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(5));  // at once
}

TEST(InProcessBus, GivesTheBytesOfTheSameParticipantsDrivenOneAtATime) {
  const Scenario s = Coupled();
  std::vector<TrajectoryRow> bus;
  RunInProcessCosim(s, MakeParticipants(s),
                    [&](std::int64_t, const TrajectoryRow& row) { bus.push_back(row); });
  // The same participants without the bus and its threads.
  const CouplingPlan plan(s);
  std::vector<TrajectoryRow> serial;
  WindowRecorder recorder(s, plan,
                          [&](std::int64_t, const TrajectoryRow& row) { serial.push_back(row); });
  SerialRun(s, &recorder);
  ASSERT_EQ(bus.size(), serial.size());
  for (std::size_t i = 0; i < bus.size(); ++i) {
    EXPECT_EQ(FormatRow(bus[i]), FormatRow(serial[i])) << "row " << i;
  }
}

}  // namespace
}  // namespace kneecosim
