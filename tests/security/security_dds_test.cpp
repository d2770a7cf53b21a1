// DDS Security for real: DomainParticipants of Debian's Fast DDS 2.9.1 in this process, secured
// with the properties of SecurityProperties() and the folders `security init` writes, show that
//   (a) a sample from left_leg reaches crank and the observer (authentication, remote
//       permission checks and encryption all pass), and how long secure discovery takes;
//   (b) a participant whose certificates come from another `security init` CA, and a participant
//       without security, match nobody and receive nothing within kSilence;
//   (c) the local permission checks refuse writers (and readers) that kTopicAccess does not grant,
//       e.g. right_leg writing the left leg's state topic;
//   (d) ValidateSecurityDir refuses a folder Fast DDS would fail on.
// Intraprocess delivery is switched off so that every sample crosses a transport, encrypted.
// Every wait has a timeout; nothing sleeps.

#include <fastrtps/attributes/LibrarySettingsAttributes.h>
#include <fastrtps/xmlparser/XMLProfileManager.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <cstring>
#include <deque>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TopicDataType.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <filesystem>
#include <functional>
#include <iostream>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "dds/topics.h"
#include "model/errors.h"
#include "security/security.h"

// Sanitized builds (the asan preset): two defects inside Debian's libfastrtps 2.9.1 itself, not
// in kneecosim, are tolerated here so that the rest stays checked.
// - RTPSReader's destructor deletes an object with a mismatching size (new-delete-type-mismatch).
// - PKIDH::begin_handshake_reply leaks the remote certificate when the handshake fails, which is
//   what ForeignCredentialsAndNoCredentialsMatchNobody provokes. The slow unwinder is needed to
//   see that frame above libcrypto (built without frame pointers).
extern "C" const char* __asan_default_options() {
  return "new_delete_type_mismatch=0:fast_unwind_on_malloc=0";
}
extern "C" const char* __lsan_default_suppressions() {
  return "leak:eprosima::fastrtps::rtps::security::PKIDH::begin_handshake_reply\n";
}

namespace kneecosim::security {
namespace {

namespace fs = std::filesystem;
namespace fdds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;
using ReturnCode_t = eprosima::fastrtps::types::ReturnCode_t;
using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

/// Upper bound for anything that should happen (secure discovery on a loaded 2-core VM).
constexpr milliseconds kEventTimeout{15000};
/// How long something that must not happen is given to happen anyway.
constexpr milliseconds kSilence{3000};

constexpr const char* kLeftLegState = topics::TopicName(topics::TopicId::kLeftLegState);
/// The partition the run-scoped topics are opened in here (as a node of run "test" would).
constexpr const char* kTestRunPartition = "kneecosim/run/test";

/// A domain id per run (and per test) so that parallel runs do not meet: 150-229.
int TestDomain(int offset) { return 150 + static_cast<int>(::getpid() % 20) * 4 + offset; }

/// The test's wire type: one unsigned 64-bit counter, CDR little endian.
struct Counter {
  std::uint64_t value = 0;
};

class CounterType final : public fdds::TopicDataType {
 public:
  static constexpr std::uint32_t kSize = 4 + 8;  // encapsulation header + value
  CounterType() {
    setName("kneecosim_test::Counter");
    m_typeSize = kSize;
    m_isGetKeyDefined = false;
  }
  bool serialize(void* data, rtps::SerializedPayload_t* payload) override {
    if (payload->max_size < kSize) return false;
    const unsigned char header[4] = {0x00, 0x01, 0x00, 0x00};  // CDR_LE
    std::memcpy(payload->data, header, sizeof header);
    std::memcpy(payload->data + 4, &static_cast<Counter*>(data)->value, 8);
    payload->length = kSize;
    payload->encapsulation = CDR_LE;
    return true;
  }
  bool deserialize(rtps::SerializedPayload_t* payload, void* data) override {
    if (payload->length != kSize) return false;
    std::memcpy(&static_cast<Counter*>(data)->value, payload->data + 4, 8);
    return true;
  }
  std::function<std::uint32_t()> getSerializedSizeProvider(void*) override {
    return [] { return kSize; };
  }
  void* createData() override { return new Counter(); }
  void deleteData(void* data) override { delete static_cast<Counter*>(data); }
  bool getKey(void*, rtps::InstanceHandle_t*, bool) override { return false; }
};

/// A value written by Fast DDS threads and waited for by the test thread.
template <class T>
class Watched {
 public:
  template <class Change>
  void Update(Change change) {
    {
      std::lock_guard lock(mutex_);
      change(value_);
    }
    changed_.notify_all();
  }
  /// True once `done(value)` holds, false if it still does not after `timeout`.
  template <class Predicate>
  bool WaitUntil(milliseconds timeout, Predicate done) {
    std::unique_lock lock(mutex_);
    return changed_.wait_for(lock, timeout, [&] { return done(value_); });
  }
  T Get() {
    std::lock_guard lock(mutex_);
    return value_;
  }

 private:
  std::mutex mutex_;
  std::condition_variable changed_;
  T value_{};
};

struct WriterProbe final : fdds::DataWriterListener {
  fdds::DataWriter* writer = nullptr;
  Watched<int> matched;  ///< readers currently matched
  void on_publication_matched(fdds::DataWriter*,
                              const fdds::PublicationMatchedStatus& status) override {
    matched.Update([&](int& count) { count = status.current_count; });
  }
};

struct ReaderProbe final : fdds::DataReaderListener {
  struct Seen {
    int matched = 0;  ///< writers currently matched
    std::vector<std::uint64_t> values;
  };
  fdds::DataReader* reader = nullptr;
  Watched<Seen> seen;
  void on_subscription_matched(fdds::DataReader*,
                               const fdds::SubscriptionMatchedStatus& status) override {
    seen.Update([&](Seen& s) { s.matched = status.current_count; });
  }
  void on_data_available(fdds::DataReader* data_reader) override {
    Counter sample;
    fdds::SampleInfo info;
    while (data_reader->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
      if (info.valid_data) seen.Update([&](Seen& s) { s.values.push_back(sample.value); });
    }
  }
};

struct Authentications {
  int authorized = 0;
  int unauthorized = 0;
  std::vector<Clock::time_point> authorized_at;  ///< when each remote was authorized
};

/// One DomainParticipant (secured if `properties` is not empty) with a publisher, a subscriber
/// and the probes of its endpoints; deletes all of it, participant first, then the probes.
class TestParticipant final : public fdds::DomainParticipantListener {
 public:
  TestParticipant(int domain, const std::string& name,
                  const std::vector<std::pair<std::string, std::string>>& properties) {
    fdds::DomainParticipantQos qos = fdds::PARTICIPANT_QOS_DEFAULT;
    qos.name(name);
    for (const auto& [key, value] : properties)
      qos.properties().properties().emplace_back(key, value);
    // StatusMask::none(): with data_on_readers enabled here, Fast DDS would call this listener's
    // on_data_on_readers instead of the readers' on_data_available. The authentication callback
    // is not masked.
    participant_ = fdds::DomainParticipantFactory::get_instance()->create_participant(
        domain, qos, this, fdds::StatusMask::none());
    if (participant_ == nullptr) return;
    publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
    subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
    // The run-scoped topics (dds/topics.h) in a run's partition, as the nodes open them.
    fdds::PublisherQos run_publisher_qos = fdds::PUBLISHER_QOS_DEFAULT;
    run_publisher_qos.partition().push_back(kTestRunPartition);
    fdds::SubscriberQos run_subscriber_qos = fdds::SUBSCRIBER_QOS_DEFAULT;
    run_subscriber_qos.partition().push_back(kTestRunPartition);
    run_publisher_ = participant_->create_publisher(run_publisher_qos);
    run_subscriber_ = participant_->create_subscriber(run_subscriber_qos);
    fdds::TypeSupport type(new CounterType());
    registered_ = type.register_type(participant_) == ReturnCode_t::RETCODE_OK;
  }
  ~TestParticipant() override {
    if (participant_ == nullptr) return;
    participant_->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  }
  TestParticipant(const TestParticipant&) = delete;
  TestParticipant& operator=(const TestParticipant&) = delete;

  /// False if Fast DDS refused the participant or its publisher, subscriber or type.
  bool ok() const {
    return participant_ != nullptr && publisher_ != nullptr && subscriber_ != nullptr &&
           run_publisher_ != nullptr && run_subscriber_ != nullptr && registered_;
  }

  /// The topic `name` (created on first use); nullptr if Fast DDS refuses it.
  fdds::Topic* GetTopic(const std::string& name) {
    if (fdds::TopicDescription* found = participant_->lookup_topicdescription(name)) {
      return static_cast<fdds::Topic*>(found);
    }
    return participant_->create_topic(name, "kneecosim_test::Counter", fdds::TOPIC_QOS_DEFAULT);
  }

  /// A RELIABLE, TRANSIENT_LOCAL writer, in the run's partition if the table's topic is
  /// run-scoped (or `default_partition` is false); its probe's `writer` is nullptr if Fast DDS
  /// refused it.
  WriterProbe& CreateWriter(const std::string& topic_name) {
    const topics::Topic* row = topics::FindTopic(topic_name);
    return CreateWriter(topic_name, row == nullptr || !row->run_scoped);
  }
  WriterProbe& CreateWriter(const std::string& topic_name, bool default_partition) {
    WriterProbe& probe = *writer_probes_.emplace_back(std::make_unique<WriterProbe>());
    if (fdds::Topic* topic = GetTopic(topic_name)) {
      fdds::DataWriterQos qos = fdds::DATAWRITER_QOS_DEFAULT;
      qos.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
      qos.durability().kind = fdds::TRANSIENT_LOCAL_DURABILITY_QOS;
      probe.writer =
          (default_partition ? publisher_ : run_publisher_)->create_datawriter(topic, qos, &probe);
    }
    return probe;
  }

  /// A RELIABLE, TRANSIENT_LOCAL reader, in the partition as CreateWriter's; its probe's
  /// `reader` is nullptr if Fast DDS refused it.
  ReaderProbe& CreateReader(const std::string& topic_name) {
    const topics::Topic* row = topics::FindTopic(topic_name);
    return CreateReader(topic_name, row == nullptr || !row->run_scoped);
  }
  ReaderProbe& CreateReader(const std::string& topic_name, bool default_partition) {
    ReaderProbe& probe = *reader_probes_.emplace_back(std::make_unique<ReaderProbe>());
    if (fdds::Topic* topic = GetTopic(topic_name)) {
      fdds::DataReaderQos qos = fdds::DATAREADER_QOS_DEFAULT;
      qos.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
      qos.durability().kind = fdds::TRANSIENT_LOCAL_DURABILITY_QOS;
      probe.reader = (default_partition ? subscriber_ : run_subscriber_)
                         ->create_datareader(topic, qos, &probe);
    }
    return probe;
  }

  Watched<Authentications>& authentications() { return authentications_; }

  void onParticipantAuthentication(fdds::DomainParticipant*,
                                   rtps::ParticipantAuthenticationInfo&& info) override {
    const bool authorized =
        info.status == rtps::ParticipantAuthenticationInfo::AUTHORIZED_PARTICIPANT;
    const Clock::time_point now = Clock::now();
    authentications_.Update([&](Authentications& a) {
      if (!authorized) {
        ++a.unauthorized;
        return;
      }
      ++a.authorized;
      a.authorized_at.push_back(now);
    });
  }

 private:
  // The probes outlive the entities that call them: they are members, the entities are deleted
  // in the destructor's body.
  std::deque<std::unique_ptr<WriterProbe>> writer_probes_;
  std::deque<std::unique_ptr<ReaderProbe>> reader_probes_;
  Watched<Authentications> authentications_;
  fdds::DomainParticipant* participant_ = nullptr;
  fdds::Publisher* publisher_ = nullptr;
  fdds::Subscriber* subscriber_ = nullptr;
  fdds::Publisher* run_publisher_ = nullptr;
  fdds::Subscriber* run_subscriber_ = nullptr;
  bool registered_ = false;
};

double MillisecondsBetween(Clock::time_point start, Clock::time_point end) {
  return std::chrono::duration<double, std::milli>(end - start).count();
}
double MillisecondsSince(Clock::time_point start) {
  return MillisecondsBetween(start, Clock::now());
}

class SecureDdsTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // Two participants in one process would otherwise hand samples over in memory, bypassing
    // the transports and with them the encryption.
    eprosima::fastrtps::LibrarySettingsAttributes settings;
    settings.intraprocess_delivery = eprosima::fastrtps::INTRAPROCESS_OFF;
    eprosima::fastrtps::xmlparser::XMLProfileManager::library_settings(settings);
  }
  void SetUp() override {
    std::string pattern = (fs::temp_directory_path() / "kneecosim_security_dds.XXXXXX").string();
    ASSERT_NE(::mkdtemp(pattern.data()), nullptr) << std::strerror(errno);
    base_ = pattern;
    keys_ = base_ / "keys";
    InitSecurityDir(keys_, 30);
  }
  void TearDown() override {
    std::error_code ignored;
    fs::remove_all(base_, ignored);
  }
  /// The properties for `identity` from the folder `dir`, checked first.
  static std::vector<std::pair<std::string, std::string>> Secured(const fs::path& dir,
                                                                  const std::string& identity) {
    ValidateSecurityDir(dir, identity);
    return SecurityProperties(dir, identity);
  }
  fs::path base_;
  fs::path keys_;
};

TEST_F(SecureDdsTest, ASampleFromLeftLegReachesCrankAndTheObserver) {
  const int domain = TestDomain(0);
  const Clock::time_point start = Clock::now();
  TestParticipant left_leg(domain, "left_leg", Secured(keys_, "left_leg"));
  TestParticipant crank(domain, "crank", Secured(keys_, "crank"));
  TestParticipant observer(domain, "observer", Secured(keys_, "observer"));
  ASSERT_TRUE(left_leg.ok() && crank.ok() && observer.ok()) << "Fast DDS refused a participant";
  const double created_ms = MillisecondsSince(start);

  WriterProbe& writer = left_leg.CreateWriter(kLeftLegState);
  ReaderProbe& crank_reader = crank.CreateReader(kLeftLegState);
  ReaderProbe& observer_reader = observer.CreateReader(kLeftLegState);
  ASSERT_NE(writer.writer, nullptr);
  ASSERT_NE(crank_reader.reader, nullptr);
  ASSERT_NE(observer_reader.reader, nullptr);

  ASSERT_TRUE(left_leg.authentications().WaitUntil(kEventTimeout, [](const Authentications& a) {
    return a.authorized >= 2;
  })) << "left_leg did not authenticate crank and observer";
  const double authenticated_ms = MillisecondsSince(start);
  ASSERT_TRUE(writer.matched.WaitUntil(kEventTimeout, [](int count) { return count == 2; }))
      << "left_leg's writer matched " << writer.matched.Get() << " of 2 readers";
  const double matched_ms = MillisecondsSince(start);

  Counter sample{42};
  ASSERT_TRUE(writer.writer->write(&sample));
  const auto received = [](const ReaderProbe::Seen& s) { return !s.values.empty(); };
  ASSERT_TRUE(crank_reader.seen.WaitUntil(kEventTimeout, received)) << "crank received nothing";
  ASSERT_TRUE(observer_reader.seen.WaitUntil(kEventTimeout, received))
      << "the observer received nothing";
  const double received_ms = MillisecondsSince(start);
  EXPECT_EQ(crank_reader.seen.Get().values, std::vector<std::uint64_t>{42});
  EXPECT_EQ(observer_reader.seen.Get().values, std::vector<std::uint64_t>{42});
  EXPECT_EQ(left_leg.authentications().Get().unauthorized, 0);

  std::cout << "secure discovery (3 participants, domain " << domain << "): created " << created_ms
            << " ms, left_leg authorized";
  for (const Clock::time_point at : left_leg.authentications().Get().authorized_at) {
    std::cout << " " << MillisecondsBetween(start, at);
  }
  std::cout << " ms, both authorized " << authenticated_ms << " ms, matched " << matched_ms
            << " ms, sample received " << received_ms << " ms after start\n";
  RecordProperty("secure_created_ms", std::to_string(created_ms));
  RecordProperty("secure_authenticated_ms", std::to_string(authenticated_ms));
  RecordProperty("secure_matched_ms", std::to_string(matched_ms));
  RecordProperty("secure_received_ms", std::to_string(received_ms));
}

/// The same exchange without security, for comparison of the discovery times.
TEST_F(SecureDdsTest, UnsecuredReferenceForTheDiscoveryTime) {
  const int domain = TestDomain(1);
  const Clock::time_point start = Clock::now();
  TestParticipant left_leg(domain, "left_leg", {});
  TestParticipant crank(domain, "crank", {});
  ASSERT_TRUE(left_leg.ok() && crank.ok());
  const double created_ms = MillisecondsSince(start);
  WriterProbe& writer = left_leg.CreateWriter(kLeftLegState);
  ReaderProbe& reader = crank.CreateReader(kLeftLegState);
  ASSERT_NE(writer.writer, nullptr);
  ASSERT_NE(reader.reader, nullptr);
  ASSERT_TRUE(writer.matched.WaitUntil(kEventTimeout, [](int count) { return count == 1; }));
  const double matched_ms = MillisecondsSince(start);
  Counter sample{7};
  ASSERT_TRUE(writer.writer->write(&sample));
  ASSERT_TRUE(reader.seen.WaitUntil(kEventTimeout,
                                    [](const ReaderProbe::Seen& s) { return !s.values.empty(); }));
  const double received_ms = MillisecondsSince(start);
  std::cout << "unsecured discovery (2 participants, domain " << domain << "): created "
            << created_ms << " ms, matched " << matched_ms << " ms, sample received " << received_ms
            << " ms after start\n";
  RecordProperty("unsecured_matched_ms", std::to_string(matched_ms));
}

TEST_F(SecureDdsTest, ForeignCredentialsAndNoCredentialsMatchNobody) {
  const int domain = TestDomain(2);
  const fs::path foreign_keys = base_ / "foreign";
  InitSecurityDir(foreign_keys, 30);

  TestParticipant left_leg(domain, "left_leg", Secured(keys_, "left_leg"));
  TestParticipant crank(domain, "crank", Secured(keys_, "crank"));
  // Same identity names, same CA subject name, a different CA key.
  TestParticipant foreign_crank(domain, "crank", Secured(foreign_keys, "crank"));
  TestParticipant plain(domain, "plain", {});
  ASSERT_TRUE(left_leg.ok() && crank.ok() && foreign_crank.ok() && plain.ok());

  WriterProbe& writer = left_leg.CreateWriter(kLeftLegState);
  ReaderProbe& crank_reader = crank.CreateReader(kLeftLegState);
  ReaderProbe& foreign_reader = foreign_crank.CreateReader(kLeftLegState);
  ReaderProbe& plain_reader = plain.CreateReader(kLeftLegState);
  WriterProbe& plain_writer = plain.CreateWriter(kLeftLegState);
  ASSERT_NE(writer.writer, nullptr);
  ASSERT_NE(crank_reader.reader, nullptr);
  ASSERT_NE(foreign_reader.reader, nullptr) << "crank may read left_leg/state in its own domain";
  ASSERT_NE(plain_reader.reader, nullptr);
  ASSERT_NE(plain_writer.writer, nullptr);

  // The legitimate pair works in this very domain, at this very time.
  ASSERT_TRUE(crank_reader.seen.WaitUntil(
      kEventTimeout, [](const ReaderProbe::Seen& s) { return s.matched >= 1; }));
  Counter genuine{42};
  ASSERT_TRUE(writer.writer->write(&genuine));
  Counter forged{666};
  ASSERT_TRUE(plain_writer.writer->write(&forged));
  ASSERT_TRUE(crank_reader.seen.WaitUntil(
      kEventTimeout, [](const ReaderProbe::Seen& s) { return !s.values.empty(); }));

  // Give the intruders kSilence to match or receive anything. They had at least as long as the
  // legitimate crank needed. The unsecured participant's reader and writer match each other, and
  // nothing else.
  const Clock::time_point silence_start = Clock::now();
  EXPECT_FALSE(foreign_reader.seen.WaitUntil(kSilence, [](const ReaderProbe::Seen& s) {
    return s.matched > 0 || !s.values.empty();
  })) << "a crank with certificates of another CA matched or received a sample";
  EXPECT_GE(MillisecondsSince(silence_start), kSilence.count() - 1.0);
  const ReaderProbe::Seen plain_seen = plain_reader.seen.Get();
  EXPECT_EQ(plain_seen.matched, 1) << "the unsecured reader matched a secure writer";
  EXPECT_EQ(std::count(plain_seen.values.begin(), plain_seen.values.end(), 42), 0)
      << "the unsecured reader received left_leg's sample";
  EXPECT_EQ(plain_writer.matched.Get(), 1) << "the unsecured writer matched a secure reader";
  EXPECT_EQ(writer.matched.Get(), 1) << "left_leg's writer matched more than the genuine crank";
  EXPECT_EQ(crank_reader.seen.Get().values, std::vector<std::uint64_t>{42})
      << "crank accepted a sample from the unsecured writer";
  const Authentications foreign = foreign_crank.authentications().Get();
  EXPECT_EQ(foreign.authorized, 0);
  EXPECT_GE(foreign.unauthorized, 1) << "Fast DDS did not report the failed handshake";
  std::cout << "foreign crank: " << foreign.unauthorized
            << " failed authentications reported; left_leg: "
            << left_leg.authentications().Get().unauthorized << "\n";
}

TEST_F(SecureDdsTest, LocalPermissionChecksRefuseWhatTheTableDoesNotGrant) {
  const int domain = TestDomain(3);
  TestParticipant right_leg(domain, "right_leg", Secured(keys_, "right_leg"));
  TestParticipant left_leg(domain, "left_leg", Secured(keys_, "left_leg"));
  TestParticipant observer(domain, "observer", Secured(keys_, "observer"));
  ASSERT_TRUE(right_leg.ok() && left_leg.ok() && observer.ok());

  // Fast DDS 2.9 does not check topic creation; the writer is what must be refused.
  ASSERT_NE(right_leg.GetTopic(kLeftLegState), nullptr);
  EXPECT_EQ(right_leg.CreateWriter(kLeftLegState).writer, nullptr)
      << "right_leg may not write left_leg's state";
  EXPECT_NE(right_leg.CreateReader(kLeftLegState).reader, nullptr) << "but it may read it";
  EXPECT_NE(right_leg.CreateWriter(topics::TopicName(topics::TopicId::kRightLegState)).writer,
            nullptr);
  EXPECT_EQ(right_leg.CreateWriter(topics::TopicName(topics::TopicId::kGrant)).writer, nullptr)
      << "only the orchestrator grants steps";

  EXPECT_EQ(left_leg.CreateWriter(topics::TopicName(topics::TopicId::kCrankState)).writer, nullptr);
  EXPECT_NE(left_leg.CreateReader(topics::TopicName(topics::TopicId::kRightLegState)).reader,
            nullptr)
      << "left_leg reads right_leg's waveforms (their residuals decide a window)";
  EXPECT_EQ(left_leg.CreateReader(topics::TopicName(topics::TopicId::kAnnounce)).reader, nullptr)
      << "left_leg does not read the announces";
  EXPECT_NE(left_leg.CreateWriter(kLeftLegState).writer, nullptr);
  // (Fast DDS 2.9 checks a local endpoint's partitions against those of every criteria of the
  // grant, not only the criteria naming its topic: a run-scoped topic in the default partition
  // passes because the grant's handshake criteria allow it. A folder without the run partitions
  // is refused: ValidateSecurityDir, security_init_test.)
  EXPECT_NE(left_leg.CreateReader(topics::TopicName(topics::TopicId::kAnnounceAck)).reader,
            nullptr);
  EXPECT_EQ(left_leg.CreateWriter("elsewhere/state").writer, nullptr)
      << "a topic outside the governance cannot be used";

  EXPECT_EQ(observer.CreateWriter(topics::TopicName(topics::TopicId::kAbort)).writer, nullptr)
      << "the observer publishes nothing";
  EXPECT_EQ(observer.CreateWriter(kLeftLegState).writer, nullptr);
  EXPECT_NE(observer.CreateReader(topics::TopicName(topics::TopicId::kCrankState)).reader, nullptr);
  EXPECT_NE(observer.CreateReader(topics::TopicName(topics::TopicId::kConfig)).reader, nullptr);
}

TEST_F(SecureDdsTest, ValidateSecurityDirCatchesWhatFastDdsOnlyLogs) {
  fs::remove(keys_ / "crank.key");
  EXPECT_THROW(Secured(keys_, "crank"), ConfigError);
  // What Fast DDS does with the same folder: no participant; the reason only goes to its log.
  TestParticipant crank(TestDomain(3), "crank", SecurityProperties(keys_, "crank"));
  EXPECT_FALSE(crank.ok());
}

}  // namespace
}  // namespace kneecosim::security
