// kneecosim_rogue_participant: an intruder for tests/secure. A plain Fast DDS participant (no
// security, or with the certificates of `--security DIR --identity ID`, e.g. from another CA)
// that tries to read the kneecosim state topics, or to inject forged crank states (to the legs)
// and crank records (to the orchestrator) into a run.
//   kneecosim_rogue_participant read DOMAIN SECONDS [--security DIR --identity ID]
//   kneecosim_rogue_participant inject DOMAIN SECONDS RUN_ID [--steps N]
//                               [--security DIR --identity ID]
// It prints one line `matched=N samples=M` (read: writers matched, samples received; inject:
// readers matched on both topics, samples written) and exits 0; 3 if its participant cannot be
// created. Every wait is bounded by SECONDS.

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "dds/topics.h"
#include "idl/kneecosimPubSubTypes.h"
#include "security/security.h"

namespace fdds = eprosima::fastdds::dds;
using kneecosim::CrankPoint;
using kneecosim::CrankWaveformMsg;
using kneecosim::CrankWaveformMsgPubSubType;
using ReturnCode_t = eprosima::fastrtps::types::ReturnCode_t;

namespace {

std::atomic<int> matched{0};
std::atomic<long> samples{0};
/// SIGTERM ends the run early, with the counts printed as at the deadline.
volatile std::sig_atomic_t stop_requested = 0;
extern "C" void RequestStop(int) { stop_requested = 1; }
bool Running(std::chrono::steady_clock::time_point deadline) {
  return stop_requested == 0 && std::chrono::steady_clock::now() < deadline;
}

struct CountingReader final : fdds::DataReaderListener {
  void on_data_available(fdds::DataReader* reader) override {
    CrankWaveformMsg message;
    fdds::SampleInfo info;
    while (reader->take_next_sample(&message, &info) == ReturnCode_t::RETCODE_OK) {
      if (info.valid_data) ++samples;
    }
  }
  void on_subscription_matched(fdds::DataReader*,
                               const fdds::SubscriptionMatchedStatus& status) override {
    if (status.current_count_change > 0) matched += status.current_count_change;
  }
};

struct CountingWriter final : fdds::DataWriterListener {
  void on_publication_matched(fdds::DataWriter*,
                              const fdds::PublicationMatchedStatus& status) override {
    if (status.current_count_change > 0) matched += status.current_count_change;
  }
};

}  // namespace

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr,
                 "usage: %s read|inject DOMAIN SECONDS [RUN_ID] [--steps N] [--security DIR "
                 "--identity ID]\n",
                 argv[0]);
    return 64;
  }
  const std::string mode = argv[1];
  const int domain = std::atoi(argv[2]);
  const double seconds = std::atof(argv[3]);
  int next = 4;
  std::string run_id;
  if (mode == "inject") {
    if (argc < 5) return 64;
    run_id = argv[next++];
  }
  std::string security_dir, identity;
  long forged_steps = 2000;
  for (; next + 1 < argc; next += 2) {
    if (std::strcmp(argv[next], "--security") == 0) security_dir = argv[next + 1];
    if (std::strcmp(argv[next], "--identity") == 0) identity = argv[next + 1];
    if (std::strcmp(argv[next], "--steps") == 0) forged_steps = std::atol(argv[next + 1]);
  }

  fdds::DomainParticipantQos qos = fdds::PARTICIPANT_QOS_DEFAULT;
  qos.name("kneecosim-rogue");
  // As chatty as a kneecosim process (dds/bus.cpp): with Fast DDS's 3 s default, a run that
  // starts after our initial announcements could end before its processes hear of us.
  qos.wire_protocol().builtin.discovery_config.leaseDuration = eprosima::fastrtps::Duration_t(1.2);
  qos.wire_protocol().builtin.discovery_config.leaseDuration_announcementperiod =
      eprosima::fastrtps::Duration_t(0.25);
  if (!security_dir.empty()) {
    for (const auto& [name, value] :
         kneecosim::security::SecurityProperties(security_dir, identity)) {
      qos.properties().properties().emplace_back(name, value);
    }
  }
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  fdds::DomainParticipant* participant = factory->create_participant(domain, qos);
  if (participant == nullptr) {
    std::printf("participant refused\n");
    return 3;
  }
  fdds::TypeSupport type(new CrankWaveformMsgPubSubType());
  type.register_type(participant);
  fdds::Topic* topic = participant->create_topic(
      kneecosim::topics::TopicName(kneecosim::topics::TopicId::kCrankState), type.get_type_name(),
      fdds::TOPIC_QOS_DEFAULT);
  std::signal(SIGTERM, RequestStop);
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                            std::chrono::duration<double>(seconds));
  CountingReader reader_listener;
  CountingWriter writer_listener;
  if (mode == "read") {
    // Every run's partition (dds/topics.h: the state topics are run-scoped): a rogue would.
    fdds::SubscriberQos subscriber_qos = fdds::SUBSCRIBER_QOS_DEFAULT;
    subscriber_qos.partition().push_back("*");
    fdds::Subscriber* subscriber = participant->create_subscriber(subscriber_qos);
    fdds::DataReaderQos reader_qos = fdds::DATAREADER_QOS_DEFAULT;
    reader_qos.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
    reader_qos.history().kind = fdds::KEEP_ALL_HISTORY_QOS;
    subscriber->create_datareader(topic, reader_qos, &reader_listener);
    std::printf("reading\n");  // the test starts the run once the reader exists
    std::fflush(stdout);
    while (Running(deadline)) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  } else {
    fdds::PublisherQos publisher_qos = fdds::PUBLISHER_QOS_DEFAULT;
    publisher_qos.partition().push_back("*");
    fdds::Publisher* publisher = participant->create_publisher(publisher_qos);
    fdds::DataWriterQos writer_qos = fdds::DATAWRITER_QOS_DEFAULT;
    writer_qos.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
    writer_qos.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
    // KEEP_ALL with a small history: write() waits (up to 100 ms) for the readers to acknowledge,
    // so the forger goes at their pace. A KEEP_LAST flood over UDP was seen to stall delivery
    // after the first hundred samples.
    writer_qos.history().kind = fdds::KEEP_ALL_HISTORY_QOS;
    writer_qos.resource_limits().max_samples = 256;
    writer_qos.resource_limits().max_samples_per_instance = 256;
    writer_qos.resource_limits().allocated_samples = 256;
    writer_qos.reliability().max_blocking_time = eprosima::fastrtps::Duration_t(0, 100'000'000);
    // Over UDP a flood loses datagrams; repaired at Fast DDS's default 3 s heartbeat, the legs
    // would see no forged sample for seconds. kneecosim's writers use 100 ms (dds/bus.cpp).
    writer_qos.reliable_writer_qos().times.heartbeatPeriod =
        eprosima::fastrtps::Duration_t(0, 100'000'000);
    fdds::DataWriter* writer = publisher->create_datawriter(topic, writer_qos, &writer_listener);
    // A forged crank: steps 0..N-1 over and over (--steps, default 2000; at about 4,000 samples/s
    // forged steps land ahead of the real ones of a run of N steps), the right run id, a wild
    // reference angle. It would change the legs' inputs and the recorded crank if anyone accepted
    // it. Not faster: a forger that takes a whole core starves the secured processes' handshakes
    // on a 2-core machine, and Fast DDS 2.9 may then never finish one.
    long step = 0;
    while (Running(deadline)) {
      for (int i = 0; i < 50; ++i, ++step) {
        // A forged waveform of "window" step: iteration 1 (and 2), one wild point. The legs and
        // the orchestrator would take it as the crank's if they accepted its writer.
        CrankWaveformMsg message;
        std::memset(message.run_id().data(), 0, message.run_id().size());
        std::memcpy(message.run_id().data(), run_id.data(),
                    std::min(run_id.size(), message.run_id().size() - 1));
        message.window(step % forged_steps);
        message.iteration(1 + static_cast<int>(step % 2));
        message.residual(0.0);
        CrankPoint point;
        point.step(step % forged_steps + 1);
        point.theta_rad(1000.0);
        point.omega_rad_s(1000.0);
        point.alpha_rad_s2(1000.0);
        point.q_ref_rad({5.0, -5.0});
        point.q_ref_rate_rad_s({50.0, -50.0});
        message.points().push_back(point);
        if (writer->write(&message)) ++samples;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(12));
    }
  }
  std::printf("matched=%d samples=%ld\n", matched.load(), samples.load());
  std::fflush(stdout);
  participant->delete_contained_entities();
  factory->delete_participant(participant);
  return 0;
}
