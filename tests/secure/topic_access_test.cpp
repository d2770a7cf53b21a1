// Every topic the DDS layer uses (dds/bus.h) is in the access table of security/security.h, with
// the writers and readers the protocol needs (README.md, "Over DDS"): a topic missing there cannot
// be used at all once --security is on.

#include <gtest/gtest.h>

#include <string_view>

#include "dds/bus.h"
#include "security/security.h"

namespace {

using namespace kneecosim::security;
namespace bus = kneecosim::dds_internal;

const TopicAccess* Find(std::string_view topic) {
  for (const TopicAccess& row : kTopicAccess) {
    if (row.topic == topic) return &row;
  }
  return nullptr;
}

struct Expected {
  const char* topic;
  IdentitySet publishers;
  IdentitySet needed_subscribers;
};

TEST(TopicAccess, EveryDdsTopicIsInTheTableWithTheRightRoles) {
  const Expected expected[] = {
      {bus::kAnnounceTopic, kParticipants, kOrchestrator},
      {bus::kAnnounceAckTopic, kOrchestrator, kParticipants},
      {bus::kConfigTopic, kOrchestrator, kParticipants},
      {bus::kReadyTopic, kParticipants, kOrchestrator},
      {bus::kGrantTopic, kOrchestrator, kParticipants},
      {bus::kLeftLegStateTopic, kLeftLeg, kRightLeg | kCrank | kOrchestrator},
      {bus::kRightLegStateTopic, kRightLeg, kLeftLeg | kCrank | kOrchestrator},
      {bus::kCrankStateTopic, kCrank, kLeftLeg | kRightLeg | kOrchestrator},
      {bus::kDoneTopic, kParticipants, kOrchestrator},
      {bus::kAbortTopic, kAllRoles, kAllRoles},
      {bus::kRollbackTopic, kOrchestrator, kParticipants},
  };
  for (const Expected& e : expected) {
    const TopicAccess* row = Find(e.topic);
    ASSERT_NE(row, nullptr) << e.topic << " is not in kTopicAccess";
    // Exactly these writers: each role publishes only its own topics.
    EXPECT_EQ(row->publishers, e.publishers) << e.topic;
    EXPECT_EQ(row->subscribers & e.needed_subscribers, e.needed_subscribers) << e.topic;
  }
  // Every row but the observer's pattern is a topic the DDS layer uses.
  EXPECT_EQ(kTopicAccess.size(), std::size(expected) + 1);
}

TEST(TopicAccess, NoRoleMayPublishAnotherRolesState) {
  for (const char* topic :
       {bus::kLeftLegStateTopic, bus::kRightLegStateTopic, bus::kCrankStateTopic}) {
    const TopicAccess* row = Find(topic);
    ASSERT_NE(row, nullptr) << topic;
    EXPECT_EQ(__builtin_popcount(row->publishers), 1) << topic;
  }
}

TEST(TopicAccess, ObserverReadsEverythingAndWritesNothing) {
  EXPECT_TRUE(PublishTopics("observer").empty());
  const TopicAccess* row = Find("kneecosim/*");
  ASSERT_NE(row, nullptr);
  EXPECT_EQ(row->subscribers, kObserver);
}

}  // namespace
