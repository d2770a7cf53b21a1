// dds/bus.h with real Fast DDS participants in this process: a Writer and a Reader know *which*
// participants they matched (MatchedWith), not only how many, and a sample's WriterId is its
// writer's participant. The participants rely on this to tell their run's peers from an
// observer or another run's process on the same domain (docs/faults.md).
// The topic name carries this process's pid, so no other test's endpoint can match ours. Every
// wait has a timeout; nothing sleeps.

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <condition_variable>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "dds/bus.h"

namespace kneecosim {
namespace {

using dds_internal::Domain;
using dds_internal::Reader;
using dds_internal::Writer;
using dds_internal::WriterId;
using topics::kStateQos;

constexpr auto kTimeout = std::chrono::seconds(20);

/// Signals from Fast DDS threads, waited for with a timeout.
class Events {
 public:
  std::function<void()> Notifier() {
    return [this] {
      std::lock_guard lock(mutex_);
      ++count_;
      changed_.notify_all();
    };
  }
  /// True once `done()` holds (re-checked on every event), false after kTimeout.
  bool WaitFor(const std::function<bool()>& done) {
    std::unique_lock lock(mutex_);
    return changed_.wait_for(lock, kTimeout, done);
  }
  void Notify() { Notifier()(); }

 private:
  std::mutex mutex_;
  std::condition_variable changed_;
  int count_ = 0;
};

DdsOptions TestOptions() {
  DdsOptions options;
  options.domain_id = 201;
  return options;
}

std::string TestTopic() { return "kneecosim_test/matched_peers/" + std::to_string(::getpid()); }

TEST(MatchedPeersTest, WriterAndReaderNameTheParticipantsTheyMatched) {
  Domain a(TestOptions(), "matched-peers-a");
  Domain b(TestOptions(), "matched-peers-b");
  Domain c(TestOptions(), "matched-peers-c");
  ASSERT_NE(a.participant_id(), b.participant_id());
  ASSERT_NE(b.participant_id(), c.participant_id());

  Events events;
  auto writer_a = std::make_unique<Writer<CrankWaveformMsgPubSubType>>(a, TestTopic(), kStateQos,
                                                                       events.Notifier());
  auto& writer = *writer_a;
  std::optional<WriterId> sample_writer;
  std::mutex sample_mutex;
  auto reader_b = std::make_unique<Reader<CrankWaveformMsgPubSubType>>(
      b, TestTopic(), kStateQos,
      [&](const CrankWaveformMsg&, const WriterId& id) {
        {
          std::lock_guard lock(sample_mutex);
          sample_writer = id;
        }
        events.Notify();
      },
      events.Notifier());

  ASSERT_TRUE(events.WaitFor([&] {
    return writer.MatchedWith(b.participant_id()) && reader_b->MatchedWith(a.participant_id());
  })) << "a's writer and b's reader did not match within the timeout";
  EXPECT_FALSE(writer.MatchedWith(c.participant_id())) << "c has no reader yet";
  EXPECT_FALSE(writer.MatchedWith(a.participant_id())) << "a has no reader";
  EXPECT_FALSE(reader_b->MatchedWith(c.participant_id())) << "c has no writer";

  CrankWaveformMsg message;
  message.window(7);
  writer.Write(message);
  ASSERT_TRUE(events.WaitFor([&] {
    std::lock_guard lock(sample_mutex);
    return sample_writer.has_value();
  })) << "b received nothing within the timeout";
  {
    std::lock_guard lock(sample_mutex);
    EXPECT_EQ(*sample_writer, a.participant_id())
        << "a sample's WriterId is its writer's participant";
  }

  // A second reader, in c: both are matched; then b's goes and only c's is left.
  Reader<CrankWaveformMsgPubSubType> reader_c(
      c, TestTopic(), kStateQos, [](const CrankWaveformMsg&) {}, events.Notifier());
  ASSERT_TRUE(events.WaitFor([&] {
    return writer.MatchedWith(c.participant_id()) && reader_c.MatchedWith(a.participant_id());
  }));
  EXPECT_TRUE(writer.MatchedWith(b.participant_id()));
  EXPECT_EQ(writer.matched(), 2);
  reader_b.reset();
  ASSERT_TRUE(events.WaitFor([&] { return !writer.MatchedWith(b.participant_id()); }))
      << "b's reader was deleted but a's writer still names b";
  EXPECT_TRUE(writer.MatchedWith(c.participant_id()));
  EXPECT_EQ(writer.matched(), 1);

  // WriterLeft names the participant whose writer went, and only one that was matched.
  EXPECT_FALSE(reader_c.WriterLeft(a.participant_id())) << "a's writer is still there";
  EXPECT_FALSE(reader_c.WriterLeft(b.participant_id())) << "b never had a writer";
  writer_a.reset();
  ASSERT_TRUE(events.WaitFor([&] { return reader_c.WriterLeft(a.participant_id()); }))
      << "a's writer was deleted but c's reader does not say it left";
  EXPECT_FALSE(reader_c.WriterLeft(b.participant_id()));
  EXPECT_EQ(reader_c.matched(), 0);
}

// One partition per run (dds/topics.h, run_scoped): a run-scoped topic's endpoints match only
// those of the same run, an observer's match every run's, the handshake topics cross runs (a
// participant finds its run by them), and a participant started without a run id matches
// nobody's run-scoped endpoints until it joins one. The run ids carry this process's pid.
TEST(RunPartitionTest, AProcessMatchesOnlyItsOwnRunAndAnObserverEveryRun) {
  using dds_internal::Domain;
  using topics::TopicId;
  const std::string pid = std::to_string(::getpid());
  DdsOptions run_a = TestOptions();
  run_a.run_id = "partition-a-" + pid;
  DdsOptions run_b = TestOptions();
  run_b.run_id = "partition-b-" + pid;
  Domain crank_a(run_a, topics::kCrank);
  Domain orchestrator_a(run_a, topics::kOrchestrator);
  Domain left_a(run_a, topics::kLeftLeg);
  Domain left_b(run_b, topics::kLeftLeg);
  Domain joining(TestOptions(), topics::kLeftLeg);
  Domain observer(TestOptions(), topics::kObserver);
  EXPECT_EQ(crank_a.run_partition(), "kneecosim/run/" + run_a.run_id);
  EXPECT_EQ(joining.run_partition(), topics::kJoiningPartition);

  Events events;
  int received_b = 0;
  std::mutex received_mutex;
  Writer<CrankWaveformMsgPubSubType> writer(crank_a, TopicId::kCrankState, events.Notifier());
  const auto reader = [&](Domain& domain, int* received) {
    return std::make_unique<Reader<CrankWaveformMsgPubSubType>>(
        domain, TopicId::kCrankState,
        [&, received](const CrankWaveformMsg&) {
          if (received != nullptr) {
            std::lock_guard lock(received_mutex);
            ++*received;
          }
          events.Notify();
        },
        events.Notifier());
  };
  int received_a = 0, received_observer = 0;
  auto reader_a = reader(left_a, &received_a);
  auto reader_b = reader(left_b, &received_b);
  auto reader_joining = reader(joining, nullptr);
  auto reader_observer = reader(observer, &received_observer);
  // The handshake: left_b's announce reaches run a's orchestrator.
  Writer<AnnounceMsgPubSubType> announce_b(left_b, TopicId::kAnnounce, events.Notifier());
  Reader<AnnounceMsgPubSubType> announce_reader_a(
      orchestrator_a, TopicId::kAnnounce, [](const AnnounceMsg&) {}, events.Notifier());

  ASSERT_TRUE(events.WaitFor([&] {
    return writer.MatchedWith(left_a.participant_id()) &&
           writer.MatchedWith(observer.participant_id()) &&
           announce_b.MatchedWith(orchestrator_a.participant_id());
  })) << "run a's reader, the observer and the handshake";
  CrankWaveformMsg sample;
  writer.Write(sample);
  ASSERT_TRUE(events.WaitFor([&] {
    std::lock_guard lock(received_mutex);
    return received_a == 1 && received_observer == 1;
  }));
  // The joining participant moves to run a: matched there, after run b's reader was created.
  joining.JoinRun(run_a.run_id);
  EXPECT_EQ(joining.run_partition(), "kneecosim/run/" + run_a.run_id);
  ASSERT_TRUE(events.WaitFor([&] { return writer.MatchedWith(joining.participant_id()); }))
      << "JoinRun did not move the reader to run a's partition";
  EXPECT_FALSE(writer.MatchedWith(left_b.participant_id())) << "run b matched run a's writer";
  EXPECT_FALSE(reader_b->MatchedWith(crank_a.participant_id()));
  std::lock_guard lock(received_mutex);
  EXPECT_EQ(received_b, 0) << "run b got run a's sample";
}

}  // namespace
}  // namespace kneecosim
