// The topic table (dds/topics.h) is the protocol's: each role writes its own state topic only
// and everybody who steps reads it, the orchestrator alone writes the run's control topics, the
// observer reads everything and writes nothing, each row's type is the IDL's; and the DDS
// Security access table (security/security.h) is the topic table, row for row, so that a topic
// the nodes use is never missing from the permissions.

#include <gtest/gtest.h>

#include <string_view>

#include "dds/bus.h"
#include "security/security.h"

namespace {

using namespace kneecosim;
using namespace kneecosim::topics;

TEST(TopicTable, EachRoleWritesItsOwnStateAndEveryoneWhoStepsReadsIt) {
  const struct {
    Role role;
    ProcessSet process;
  } roles[] = {{Role::kLeftLeg, kLeftLeg}, {Role::kRightLeg, kRightLeg}, {Role::kCrank, kCrank}};
  for (const auto& [role, process] : roles) {
    const Topic& topic = TopicOf(dds_internal::StateTopic(role));
    EXPECT_EQ(topic.writers, process) << topic.name;
    EXPECT_EQ(topic.readers, (kRunProcesses | kObserver) & ~process) << topic.name;
    EXPECT_TRUE(topic.per_step) << topic.name;
    EXPECT_EQ(topic.qos.keep_last_depth, 0) << topic.name << ": a waveform is never overwritten";
  }
}

TEST(TopicTable, TheOrchestratorAloneWritesTheRunsControlTopics) {
  for (const TopicId id :
       {TopicId::kConfig, TopicId::kAnnounceAck, TopicId::kGrant, TopicId::kRollback}) {
    EXPECT_EQ(TopicOf(id).writers, kOrchestrator) << TopicOf(id).name;
    EXPECT_EQ(TopicOf(id).readers & kParticipants, kParticipants) << TopicOf(id).name;
  }
  for (const TopicId id : {TopicId::kAnnounce, TopicId::kReady, TopicId::kDone}) {
    EXPECT_EQ(TopicOf(id).writers, kParticipants) << TopicOf(id).name;
    EXPECT_NE(TopicOf(id).readers & kOrchestrator, 0u) << TopicOf(id).name;
  }
  // Durable where a late joiner must still get it (docs/protocol.md).
  for (const TopicId id : {TopicId::kConfig, TopicId::kGrant, TopicId::kRollback, TopicId::kDone}) {
    EXPECT_TRUE(TopicOf(id).qos.transient_local) << TopicOf(id).name;
  }
}

TEST(TopicTable, TheObserverReadsEveryTopicAndWritesNone) {
  for (const Topic& topic : kTopics) {
    EXPECT_NE(topic.readers & kObserver, 0u) << topic.name;
    EXPECT_EQ(topic.writers & kObserver, 0u) << topic.name;
    EXPECT_EQ(std::string_view(topic.name).rfind("kneecosim/", 0), 0u) << topic.name;
  }
}

TEST(TopicTable, EachRowNamesTheIdlTypeOfItsTopic) {
  using namespace dds_internal;
  const auto name = [](auto type) { return std::string(type.getName()); };
  EXPECT_EQ(TopicOf(TopicId::kConfig).type, name(RunConfigMsgPubSubType()));
  EXPECT_EQ(TopicOf(TopicId::kAnnounce).type, name(AnnounceMsgPubSubType()));
  EXPECT_EQ(TopicOf(TopicId::kAnnounceAck).type, name(AnnounceAckMsgPubSubType()));
  EXPECT_EQ(TopicOf(TopicId::kReady).type, name(ReadyMsgPubSubType()));
  EXPECT_EQ(TopicOf(TopicId::kGrant).type, name(StepGrantMsgPubSubType()));
  EXPECT_EQ(TopicOf(TopicId::kLeftLegState).type, name(LegWaveformMsgPubSubType()));
  EXPECT_EQ(TopicOf(TopicId::kRightLegState).type, name(LegWaveformMsgPubSubType()));
  EXPECT_EQ(TopicOf(TopicId::kCrankState).type, name(CrankWaveformMsgPubSubType()));
  EXPECT_EQ(TopicOf(TopicId::kDone).type, name(StepDoneMsgPubSubType()));
  EXPECT_EQ(TopicOf(TopicId::kAbort).type, name(AbortMsgPubSubType()));
  EXPECT_EQ(TopicOf(TopicId::kRollback).type, name(RollbackMsgPubSubType()));
}

TEST(TopicAccess, ThePermissionsAreTheTopicTable) {
  using security::kGovernedTopics;
  using security::kTopicAccess;
  using security::PublishTopics;
  ASSERT_EQ(kTopicAccess.size(), kTopics.size() + 1);
  for (std::size_t i = 0; i < kTopics.size(); ++i) {
    EXPECT_EQ(kTopicAccess[i].topic, kTopics[i].name);
    EXPECT_EQ(kTopicAccess[i].publishers, kTopics[i].writers) << kTopics[i].name;
    EXPECT_EQ(kTopicAccess[i].subscribers | kObserver, kTopics[i].readers) << kTopics[i].name;
  }
  EXPECT_TRUE(PublishTopics("observer").empty());
  EXPECT_EQ(kTopicAccess.back().topic, kGovernedTopics);
  EXPECT_EQ(kTopicAccess.back().subscribers, kObserver);
  EXPECT_EQ(kTopicAccess.back().publishers, kNobody);
}

}  // namespace
