// kneecosim-bench-lockstep: the wire's limit for any per-step co-simulation scheme on this
// machine. Four processes on one DDS domain, written with plain Fast DDS and nothing of
// kneecosim: three "participants" that in every step publish one small sample and wait for the
// other two participants' samples of that step (all-to-all lockstep, computing nothing), and an
// "orchestrator" that reads every sample, as kneecosim's recorder does, and prints the steps per
// second of the stepping (from the first step every participant took to the last). One topic
// per participant; each participant reads the other two.
//
//   kneecosim-bench-lockstep --role orchestrator|1|2|3 --domain N --steps N
//                            [--transport default|udp|shm] [--timeout S]
//
// QoS as kneecosim's state topics: RELIABLE, KEEP_ALL, VOLATILE, heartbeats every 100 ms,
// data-sharing off. A process waits on a condition variable its DDS listeners notify (no
// polling; measured a little faster than a WaitSet here), every wait bounded by --timeout; a
// process that times out says what it waited for and exits 1. bench/round.py starts the four.

#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>

#include <array>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "lockstepPubSubTypes.h"

namespace {

namespace fdds = eprosima::fastdds::dds;
using Clock = std::chrono::steady_clock;

struct Options {
  std::string role;
  int domain = -1;
  long long steps = 0;
  std::string transport = "udp";
  double timeout_s = 20.0;
};

[[noreturn]] void Usage(const std::string& problem) {
  std::fprintf(stderr,
               "kneecosim-bench-lockstep: %s; usage: --role orchestrator|1|2|3 --domain N "
               "--steps N [--transport default|udp|shm] [--timeout S]\n",
               problem.c_str());
  std::exit(2);
}

Options Parse(int argc, char** argv) {
  Options options;
  for (int i = 1; i < argc; ++i) {
    const std::string argument = argv[i];
    if (i + 1 >= argc) Usage("option " + argument + " needs a value");
    const std::string value = argv[++i];
    try {
      if (argument == "--role") {
        options.role = value;
      } else if (argument == "--domain") {
        options.domain = std::stoi(value);
      } else if (argument == "--steps") {
        options.steps = std::stoll(value);
      } else if (argument == "--transport") {
        options.transport = value;
      } else if (argument == "--timeout") {
        options.timeout_s = std::stod(value);
      } else {
        Usage("unknown option " + argument);
      }
    } catch (const std::logic_error&) {
      Usage(argument + " " + value + ": not a number");
    }
  }
  if (options.role != "orchestrator" && options.role != "1" && options.role != "2" &&
      options.role != "3") {
    Usage("--role " + options.role + ": expected orchestrator, 1, 2 or 3");
  }
  if (options.domain < 0 || options.domain > 232) Usage("--domain: expected 0..232");
  if (options.steps < 1) Usage("--steps: expected a whole number >= 1");
  if (options.transport != "default" && options.transport != "udp" && options.transport != "shm") {
    Usage("--transport " + options.transport + ": expected default, udp or shm");
  }
  if (!(options.timeout_s > 0)) Usage("--timeout: expected a number > 0");
  return options;
}

class Node : public fdds::DataReaderListener, public fdds::DataWriterListener {
 public:
  explicit Node(const Options& options) : options_(options) {
    fdds::DomainParticipantQos qos = fdds::PARTICIPANT_QOS_DEFAULT;
    qos.name("kneecosim-bench-lockstep " + options.role);
    if (options.transport == "udp") {
      qos.transport().use_builtin_transports = false;
      qos.transport().user_transports.push_back(
          std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>());
    } else if (options.transport == "shm") {
      qos.transport().use_builtin_transports = false;
      qos.transport().user_transports.push_back(
          std::make_shared<eprosima::fastdds::rtps::SharedMemTransportDescriptor>());
    }
    participant_ =
        fdds::DomainParticipantFactory::get_instance()->create_participant(options.domain, qos);
    if (participant_ == nullptr) throw std::runtime_error("cannot create a DDS participant");
    type_.register_type(participant_);
    for (int sender = 1; sender <= 3; ++sender) {
      topics_[sender - 1] =
          participant_->create_topic("kneecosim_bench/tick" + std::to_string(sender),
                                     type_.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    }
    publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
    subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
    fdds::DataWriterQos writer_qos = fdds::DATAWRITER_QOS_DEFAULT;
    fdds::DataReaderQos reader_qos = fdds::DATAREADER_QOS_DEFAULT;
    for (auto* history : {&writer_qos.history(), &reader_qos.history()}) {
      history->kind = fdds::KEEP_ALL_HISTORY_QOS;
    }
    writer_qos.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
    reader_qos.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
    // Volatile, as kneecosim's state topics: a sample leaves the writer's history once every
    // reader acknowledged it (nobody writes before every reader matched). A lost sample is
    // repaired at the next heartbeat: 100 ms as kneecosim's, not Fast DDS's 3 s.
    writer_qos.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
    reader_qos.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
    writer_qos.reliability().max_blocking_time = eprosima::fastrtps::Duration_t(1, 0);
    writer_qos.reliable_writer_qos().times.heartbeatPeriod =
        eprosima::fastrtps::Duration_t(0, 100'000'000);
    // Data-sharing off on every transport: its first sample after matching can be lost
    // (FASTDDS-NOTES), and the product's udp runs have it off too.
    writer_qos.data_sharing().off();
    reader_qos.data_sharing().off();
    const int me = options.role == "orchestrator" ? 0 : std::stoi(options.role);
    if (me != 0) writer_ = publisher_->create_datawriter(topics_[me - 1], writer_qos, this);
    for (int sender = 1; sender <= 3; ++sender) {
      if (sender == me) continue;
      readers_.push_back(subscriber_->create_datareader(topics_[sender - 1], reader_qos, this));
      if (readers_.back() == nullptr) throw std::runtime_error("cannot create a reader");
    }
    if (me != 0 && writer_ == nullptr) throw std::runtime_error("cannot create the writer");
  }

  ~Node() {
    participant_->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  }

  /// Waits until `done()` holds, taking every sample that arrives; false on timeout.
  template <class Done>
  bool WaitUntil(Done&& done) {
    const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                             std::chrono::duration<double>(options_.timeout_s));
    while (true) {
      TakeAll();
      if (done()) return true;
      const auto left = deadline - Clock::now();
      if (left <= Clock::duration::zero()) return false;
      std::unique_lock lock(mutex_);
      changed_.wait_for(lock, left, [&] { return events_ > 0; });
      events_ = 0;
    }
  }

  void Notify() {
    {
      std::lock_guard lock(mutex_);
      ++events_;
    }
    changed_.notify_one();
  }

  void Publish(long long step) {
    kneecosim_bench::Tick tick;
    tick.sender(static_cast<std::uint32_t>(std::stoi(options_.role)));
    tick.step(step);
    tick.value(static_cast<double>(step));
    if (!writer_->write(&tick)) throw std::runtime_error("write failed");
  }

  // Fast DDS's listener threads only say that something changed; the main thread takes.
  void on_data_available(fdds::DataReader*) override { Notify(); }
  void on_subscription_matched(fdds::DataReader*, const fdds::SubscriptionMatchedStatus&) override {
    Notify();
  }
  void on_publication_matched(fdds::DataWriter*, const fdds::PublicationMatchedStatus&) override {
    Notify();
  }
  /// Senders (1..3) heard for each step not yet complete.
  std::map<long long, std::set<std::uint32_t>> heard;

  /// Readers whose writer has matched.
  int MatchedWriters() const {
    int matched = 0;
    for (fdds::DataReader* reader : readers_) {
      fdds::SubscriptionMatchedStatus status;
      reader->get_subscription_matched_status(status);
      matched += status.current_count > 0 ? 1 : 0;
    }
    return matched;
  }
  int MatchedReaders() const {
    fdds::PublicationMatchedStatus status;
    writer_->get_publication_matched_status(status);
    return status.current_count;
  }

 private:
  void TakeAll() {
    kneecosim_bench::Tick tick;
    fdds::SampleInfo info;
    for (fdds::DataReader* reader : readers_) {
      while (reader->take_next_sample(&tick, &info) == ReturnCodeOk()) {
        if (info.valid_data) heard[tick.step()].insert(tick.sender());
      }
    }
  }
  static eprosima::fastrtps::types::ReturnCode_t ReturnCodeOk() {
    return eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK;
  }

  const Options options_;
  fdds::DomainParticipant* participant_ = nullptr;
  fdds::TypeSupport type_{new kneecosim_bench::TickPubSubType()};
  std::array<fdds::Topic*, 3> topics_{};
  fdds::Publisher* publisher_ = nullptr;
  fdds::Subscriber* subscriber_ = nullptr;
  fdds::DataWriter* writer_ = nullptr;
  std::vector<fdds::DataReader*> readers_;
  std::mutex mutex_;
  std::condition_variable changed_;
  int events_ = 0;  ///< listener calls since the main thread last looked
};

int Fail(const Options& options, const std::string& what) {
  std::fprintf(stderr, "kneecosim-bench-lockstep %s: timed out after %g s waiting for %s\n",
               options.role.c_str(), options.timeout_s, what.c_str());
  return 1;
}

int RunParticipant(const Options& options, Node& node) {
  const auto me = static_cast<std::uint32_t>(std::stoi(options.role));
  // Start only when the other two participants and the orchestrator read this writer and this
  // reader hears the other two: a sample written before matching could be lost.
  if (!node.WaitUntil([&] { return node.MatchedReaders() >= 3 && node.MatchedWriters() >= 2; })) {
    return Fail(options, "the other three processes to match");
  }
  for (long long step = 1; step <= options.steps; ++step) {
    node.Publish(step);
    const bool all = node.WaitUntil([&] {
      const auto it = node.heard.find(step);
      if (it == node.heard.end()) return false;
      std::size_t others = 0;
      for (const std::uint32_t sender : it->second) others += sender != me ? 1 : 0;
      return others >= 2;
    });
    if (!all) return Fail(options, "the others' samples of step " + std::to_string(step));
    node.heard.erase(step);
  }
  // Stay until the orchestrator has read everything (it leaves first): reliable delivery.
  node.WaitUntil([&] { return node.MatchedReaders() < 3; });
  return 0;
}

int RunOrchestrator(const Options& options, Node& node) {
  Clock::time_point first{};
  long long complete = 0;
  const bool all = node.WaitUntil([&] {
    while (true) {
      const auto it = node.heard.find(complete + 1);
      if (it == node.heard.end() || it->second.size() < 3) break;
      ++complete;
      node.heard.erase(it);
      if (complete == 1) first = Clock::now();
    }
    return complete >= options.steps;
  });
  if (!all) return Fail(options, "step " + std::to_string(complete + 1) + " of every participant");
  const double seconds = std::chrono::duration<double>(Clock::now() - first).count();
  std::printf("steps %lld seconds %.6f steps_per_second %.1f\n", options.steps - 1, seconds,
              seconds > 0 ? static_cast<double>(options.steps - 1) / seconds : 0.0);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const Options options = Parse(argc, argv);
  try {
    Node node(options);
    return options.role == "orchestrator" ? RunOrchestrator(options, node)
                                          : RunParticipant(options, node);
  } catch (const std::exception& error) {
    std::fprintf(stderr, "kneecosim-bench-lockstep %s: %s\n", options.role.c_str(), error.what());
    return 1;
  }
}
