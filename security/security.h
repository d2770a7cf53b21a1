#pragma once
/// @file
/// DDS Security for kneecosim (issue 6).
///
/// - kTopicAccess: who may publish and who may subscribe to which topic. It is the one place the
///   access policy lives; permissions.xml is generated from it.
/// - InitSecurityDir (`kneecosim security init DIR`): a self-signed CA (EC P-256, ECDSA-SHA256)
///   that is both the identity CA and the permissions CA, one certificate and key per identity,
///   and the governance and permissions documents, plain and S/MIME-signed by the CA.
/// - SecurityProperties: the DomainParticipantQos properties that switch Fast DDS's builtin
///   plugins (DDS:Auth:PKI-DH, DDS:Access:Permissions, DDS:Crypto:AES-GCM-GMAC) on for one
///   identity. No Fast DDS include here: the DDS layer copies the pairs into its QoS.
///
/// The folder DIR holds:
///   ca.pem, ca.key                    the CA (ca.key mode 0600; keep it off deployed machines)
///   <identity>.pem, <identity>.key    per identity (key mode 0600)
///   governance.xml, governance.p7s    domain rule for domains 0-232, topics kneecosim/*
///   permissions.xml, permissions.p7s  one grant per identity, default DENY

#include <array>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "dds/topics.h"

namespace kneecosim::security {

/// Every identity `security init` issues a certificate for: the certificate's CN and the stem of
/// its files. The first four are the co-simulation roles; `observer` is a passive identity for
/// inspection tools (it may subscribe to every topic and publish none).
inline constexpr std::array<std::string_view, 5> kIdentities{"left_leg", "right_leg", "crank",
                                                             "orchestrator", "observer"};

/// A set of identities: bit i stands for kIdentities[i], the topic table's process bits
/// (dds/topics.h).
using IdentitySet = topics::ProcessSet;
inline constexpr IdentitySet kNobody = topics::kNobody;
inline constexpr IdentitySet kLeftLeg = topics::kLeftLeg;
inline constexpr IdentitySet kRightLeg = topics::kRightLeg;
inline constexpr IdentitySet kCrank = topics::kCrank;
inline constexpr IdentitySet kOrchestrator = topics::kOrchestrator;
inline constexpr IdentitySet kObserver = topics::kObserver;
/// The three stepping participants.
inline constexpr IdentitySet kParticipants = topics::kParticipants;
/// Everyone that takes part in a run (not the observer).
inline constexpr IdentitySet kAllRoles = topics::kRunProcesses;
static_assert(kIdentities == topics::kProcessNames);

/// The topic expression of the governance's one topic rule.
inline constexpr std::string_view kGovernedTopics = "kneecosim/*";

/// The DDS partitions a row's topics may be used in (permissions name them; a rule without
/// partitions allows only the default one).
enum class PartitionScope : std::uint8_t {
  kDefault,  ///< the handshake topics: the default partition only
  kRun,      ///< run-scoped topics: kRunPartitions
  kAny,      ///< the observer: every partition ("*"), the default one included
};
/// The partitions of run-scoped topics: any run's, and the one a participant without a run id
/// waits in (dds/topics.h).
inline constexpr std::array<std::string_view, 2> kRunPartitions{"kneecosim/run/*",
                                                                topics::kJoiningPartition};
static_assert(kRunPartitions[0].substr(0, kRunPartitions[0].size() - 1) ==
              topics::kRunPartitionPrefix);

/// One row of the access policy: a topic name (or a POSIX fnmatch pattern, as permissions allow)
/// with the identities that may write it and those that may read it, and its partitions.
struct TopicAccess {
  std::string_view topic;
  IdentitySet publishers;
  IdentitySet subscribers;
  PartitionScope scope = PartitionScope::kDefault;
};

/// The access policy: every topic of the table (dds/topics.h) with its writers and its readers
/// but the observer, and one pattern by which the observer reads everything and writes nothing.
/// A topic missing here cannot be used at all once security is on.
inline constexpr std::array<TopicAccess, topics::kTopics.size() + 1> kTopicAccess = [] {
  std::array<TopicAccess, topics::kTopics.size() + 1> access{};
  for (std::size_t i = 0; i < topics::kTopics.size(); ++i) {
    const topics::Topic& topic = topics::kTopics[i];
    access[i] = {topic.name, topic.writers, topic.readers & ~kObserver,
                 topic.run_scoped ? PartitionScope::kRun : PartitionScope::kDefault};
  }
  access.back() = {kGovernedTopics, kNobody, kObserver, PartitionScope::kAny};
  return access;
}();

/// Governance and permissions cover every valid DDS domain id.
inline constexpr int kMaxDomainId = 232;
/// `--validity-days` default: ten years.
inline constexpr int kDefaultValidityDays = 3650;
/// O and C of every kneecosim certificate.
inline constexpr std::string_view kOrganization = "kneecosim";
inline constexpr std::string_view kCountry = "AT";
/// CN of the CA certificate.
inline constexpr std::string_view kCaCommonName = "kneecosim CA";

/// The set containing only `identity`; ConfigError listing the valid identities if it is unknown.
IdentitySet IdentityBit(std::string_view identity);

/// The topics (or patterns) `identity` may write, in kTopicAccess order.
std::vector<std::string> PublishTopics(std::string_view identity);
/// The topics (or patterns) `identity` may read, in kTopicAccess order.
std::vector<std::string> SubscribeTopics(std::string_view identity);

/// The subject of `identity`'s certificate in RFC 2253 form, "CN=<identity>,O=kneecosim,C=AT",
/// byte for byte what Fast DDS derives from the certificate and looks up in the permissions.
std::string SubjectName(std::string_view identity);

/// The governance document (unsigned): join access control on, unauthenticated participants
/// refused, discovery, liveliness and whole RTPS messages encrypted; for kGovernedTopics read and
/// write access control on, discovery and liveliness protected, metadata and data encrypted.
std::string GovernanceXml();

/// The permissions document (unsigned): one grant per identity (subject SubjectName), valid from
/// `not_before` to `not_after` (written as UTC), allowing the kTopicAccess rows on domains
/// 0-kMaxDomainId, default DENY.
std::string PermissionsXml(std::chrono::system_clock::time_point not_before,
                           std::chrono::system_clock::time_point not_after);

/// One file InitSecurityDir wrote.
struct WrittenFile {
  std::filesystem::path path;
  std::string description;
};

/// `kneecosim security init DIR`: creates the new folder `dir` (mode 0700; ConfigError if it
/// exists) with the CA, every identity's certificate and key, and the governance and permissions
/// documents plain and signed; certificates and permissions valid for `validity_days` from now.
/// On failure nothing is left behind. Returns the files in the order written.
std::vector<WrittenFile> InitSecurityDir(const std::filesystem::path& dir,
                                         int validity_days = kDefaultValidityDays);

/// The Fast DDS DomainParticipantQos properties that enable DDS Security for `identity` with
/// the files in `dir` (made absolute; URIs `file://` + absolute path):
///   dds.sec.auth.plugin = builtin.PKI-DH
///   dds.sec.auth.builtin.PKI-DH.identity_ca / .identity_certificate / .private_key
///   dds.sec.access.plugin = builtin.Access-Permissions
///   dds.sec.access.builtin.Access-Permissions.permissions_ca / .governance / .permissions
///   dds.sec.crypto.plugin = builtin.AES-GCM-GMAC
/// Checks only the identity (ConfigError if unknown); call ValidateSecurityDir for the files.
std::vector<std::pair<std::string, std::string>> SecurityProperties(
    const std::filesystem::path& dir, const std::string& identity);

/// Throws ConfigError with a one-line message naming the first file of `identity`'s set
/// (ca.pem, <identity>.pem, <identity>.key, governance.p7s, permissions.p7s) that is missing,
/// not a regular file or unreadable, or if `dir` is not a folder or `identity` is unknown.
/// Fast DDS itself fails participant creation on such a folder without saying why.
void ValidateSecurityDir(const std::filesystem::path& dir, const std::string& identity);

}  // namespace kneecosim::security
