// DDS Security artifacts for kneecosim: the documents generated from kTopicAccess, the folder
// `kneecosim security init` writes, and the Fast DDS properties that use it.
//
// Fast DDS 2.9.1 details this file relies on (tried with the library on Debian 12; each mistake
// makes create_participant return nullptr, mostly with nothing but "Cannot create participant due
// to initialization error" in the log):
// - URIs must start with "file://"; the path is what follows those 7 characters, taken verbatim
//   (no percent-decoding), so an absolute path gives "file:///abs/path". "file:/abs" is refused.
// - A grant's subject_name is compared, attribute ORDER included (blanks after commas ignored),
//   with the RFC 2253 string of the certificate subject, which lists the DER attributes last to
//   first: certificates are encoded C, O, CN so that the string reads CN=..,O=..,C=.. .
// - Validity times are parsed with std::get_time("%Y-%m-%dT%T") and std::mktime, i.e. as LOCAL
//   time, so not_before is written one day early to hold in every time zone.
// - The governance and permissions are verified with PKCS7_verify(PKCS7_TEXT) against the
//   permissions CA, which must therefore be allowed to sign S/MIME: a CA whose keyUsage lacks
//   digitalSignature is refused.

#include "security/security.h"

#include <fcntl.h>
#include <fmt/chrono.h>
#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>
#include <fstream>
#include <iterator>
#include <system_error>

#include "model/errors.h"
#include "security/pki.h"

namespace fs = std::filesystem;

namespace kneecosim::security {
namespace {

static_assert(kIdentities.size() <= 32, "IdentitySet has 32 bits");
static_assert(kLeftLeg == 1u << 0 && kRightLeg == 1u << 1 && kCrank == 1u << 2 &&
                  kOrchestrator == 1u << 3 && kObserver == 1u << 4,
              "bit i of an IdentitySet must stand for kIdentities[i]");

constexpr mode_t kPrivateMode = 0600;
constexpr mode_t kPublicMode = 0644;

std::string ValidIdentities() {
  std::string list;
  for (const std::string_view identity : kIdentities) {
    if (!list.empty()) list += ", ";
    list += identity;
  }
  return list;
}

std::vector<std::string> Topics(std::string_view identity, IdentitySet TopicAccess::*who) {
  const IdentitySet bit = IdentityBit(identity);
  std::vector<std::string> topics;
  for (const TopicAccess& row : kTopicAccess) {
    if ((row.*who & bit) != 0) topics.emplace_back(row.topic);
  }
  return topics;
}

/// `text` with the five XML special characters escaped.
std::string XmlEscape(std::string_view text) {
  std::string escaped;
  for (const char c : text) {
    switch (c) {
      case '&':
        escaped += "&amp;";
        break;
      case '<':
        escaped += "&lt;";
        break;
      case '>':
        escaped += "&gt;";
        break;
      case '"':
        escaped += "&quot;";
        break;
      case '\'':
        escaped += "&apos;";
        break;
      default:
        escaped += c;
    }
  }
  return escaped;
}

/// xs:dateTime in UTC without a zone suffix, the form Fast DDS's std::get_time parses.
std::string XmlDateTime(std::chrono::system_clock::time_point time) {
  return fmt::format("{:%Y-%m-%dT%H:%M:%S}",
                     fmt::gmtime(std::chrono::system_clock::to_time_t(time)));
}

std::string DomainsXml(std::string_view indent) {
  return fmt::format(
      "{0}<domains>\n{0}  <id_range>\n{0}    <min>0</min>\n{0}    <max>{1}</max>\n"
      "{0}  </id_range>\n{0}</domains>\n",
      indent, kMaxDomainId);
}

/// The partitions a scope's criteria name (none: the default partition only).
std::vector<std::string_view> Partitions(PartitionScope scope) {
  switch (scope) {
    case PartitionScope::kDefault:
      return {};
    case PartitionScope::kRun:
      return {kRunPartitions.begin(), kRunPartitions.end()};
    case PartitionScope::kAny:
      return {"*"};
  }
  return {};
}

/// One <publish> or <subscribe> criteria per partition scope that `identity` has a topic of,
/// each with its topics (in kTopicAccess order) and its partitions.
std::string CriteriaXml(std::string_view element, std::string_view identity,
                        IdentitySet TopicAccess::*who) {
  const IdentitySet bit = IdentityBit(identity);
  std::string xml;
  for (const PartitionScope scope :
       {PartitionScope::kDefault, PartitionScope::kRun, PartitionScope::kAny}) {
    std::string topics;
    for (const TopicAccess& row : kTopicAccess) {
      if ((row.*who & bit) != 0 && row.scope == scope) {
        topics += fmt::format("            <topic>{}</topic>\n", XmlEscape(row.topic));
      }
    }
    if (topics.empty()) continue;
    xml +=
        fmt::format("        <{}>\n          <topics>\n{}          </topics>\n", element, topics);
    const std::vector<std::string_view> partitions = Partitions(scope);
    if (!partitions.empty()) {
      xml += "          <partitions>\n";
      for (const std::string_view partition : partitions) {
        xml += fmt::format("            <partition>{}</partition>\n", XmlEscape(partition));
      }
      xml += "          </partitions>\n";
    }
    xml += fmt::format("        </{}>\n", element);
  }
  return xml;
}

/// Creates `path` exclusively (never over an existing file) with permission bits exactly `mode`.
void WriteNewFile(const fs::path& path, std::string_view content, mode_t mode) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, mode);
  if (fd < 0) {
    throw Error(fmt::format("cannot create {}: {}", path.string(), std::strerror(errno)));
  }
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  // The umask may have taken bits away; a key must be 0600, not 0400 or 0000.
  if (::fchmod(fd, mode) != 0) {
    throw Error(fmt::format("cannot set the mode of {}: {}", path.string(), std::strerror(errno)));
  }
  std::size_t written = 0;
  while (written < content.size()) {
    const ssize_t n = ::write(fd, content.data() + written, content.size() - written);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      throw Error(fmt::format("cannot write {}: {}", path.string(), std::strerror(errno)));
    }
    written += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0) {
    throw Error(fmt::format("cannot write {}: {}", path.string(), std::strerror(errno)));
  }
}

/// Removes the folder InitSecurityDir created unless it completed: half a key store is worse than
/// none (ValidateSecurityDir might accept it for one identity and not for another).
class RemoveUnlessCommitted {
 public:
  explicit RemoveUnlessCommitted(fs::path dir) : dir_(std::move(dir)) {}
  ~RemoveUnlessCommitted() {
    if (committed_) return;
    std::error_code ignored;
    fs::remove_all(dir_, ignored);
  }
  RemoveUnlessCommitted(const RemoveUnlessCommitted&) = delete;
  RemoveUnlessCommitted& operator=(const RemoveUnlessCommitted&) = delete;
  void Commit() { committed_ = true; }

 private:
  fs::path dir_;
  bool committed_ = false;
};

void CreateNewFolder(const fs::path& requested) {
  if (requested.empty()) throw ConfigError("security init: the folder name is empty");
  // "keys/" names the folder "keys".
  const fs::path dir = requested.has_filename() ? requested : requested.parent_path();
  std::error_code error;
  if (fs::exists(fs::symlink_status(dir, error))) {
    throw ConfigError(fmt::format(
        "security init {}: the folder already exists; security init never writes over keys: "
        "choose a new folder",
        requested.string()));
  }
  if (dir.has_parent_path()) fs::create_directories(dir.parent_path(), error);
  if (::mkdir(dir.c_str(), 0700) != 0) {
    if (errno == EEXIST) {
      throw ConfigError(fmt::format(
          "security init {}: the folder already exists (it appeared meanwhile)", dir.string()));
    }
    throw ConfigError(fmt::format("security init {}: cannot create the folder: {}", dir.string(),
                                  std::strerror(errno)));
  }
  // Exactly 0700 whatever the umask: the folder holds private keys.
  if (::chmod(dir.c_str(), 0700) != 0) {
    throw Error(fmt::format("cannot set the mode of {}: {}", dir.string(), std::strerror(errno)));
  }
}

pki::DistinguishedName IdentityName(std::string_view identity) {
  return {std::string(identity), std::string(kOrganization), std::string(kCountry)};
}

}  // namespace

IdentitySet IdentityBit(std::string_view identity) {
  for (std::size_t i = 0; i < kIdentities.size(); ++i) {
    if (kIdentities[i] == identity) return IdentitySet{1} << i;
  }
  throw ConfigError(fmt::format("security identity '{}' is unknown; valid identities: {}", identity,
                                ValidIdentities()));
}

std::vector<std::string> PublishTopics(std::string_view identity) {
  return Topics(identity, &TopicAccess::publishers);
}

std::vector<std::string> SubscribeTopics(std::string_view identity) {
  return Topics(identity, &TopicAccess::subscribers);
}

std::string SubjectName(std::string_view identity) {
  IdentityBit(identity);  // throws if unknown
  return fmt::format("CN={},O={},C={}", identity, kOrganization, kCountry);
}

std::string GovernanceXml() {
  // Element order as in the OMG schema: Fast DDS's parser expects exactly this sequence.
  return fmt::format(
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      "<!-- kneecosim DDS Security governance, generated by `kneecosim security init`. -->\n"
      "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\"\n"
      "     xsi:noNamespaceSchemaLocation="
      "\"http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd\">\n"
      "  <domain_access_rules>\n"
      "    <domain_rule>\n"
      "{}"
      "      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>\n"
      "      <enable_join_access_control>true</enable_join_access_control>\n"
      "      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>\n"
      "      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>\n"
      "      <rtps_protection_kind>ENCRYPT</rtps_protection_kind>\n"
      "      <topic_access_rules>\n"
      "        <topic_rule>\n"
      "          <topic_expression>{}</topic_expression>\n"
      "          <enable_discovery_protection>true</enable_discovery_protection>\n"
      "          <enable_liveliness_protection>true</enable_liveliness_protection>\n"
      "          <enable_read_access_control>true</enable_read_access_control>\n"
      "          <enable_write_access_control>true</enable_write_access_control>\n"
      "          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>\n"
      "          <data_protection_kind>ENCRYPT</data_protection_kind>\n"
      "        </topic_rule>\n"
      "      </topic_access_rules>\n"
      "    </domain_rule>\n"
      "  </domain_access_rules>\n"
      "</dds>\n",
      DomainsXml("      "), XmlEscape(kGovernedTopics));
}

std::string PermissionsXml(std::chrono::system_clock::time_point not_before,
                           std::chrono::system_clock::time_point not_after) {
  std::string xml =
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      "<!-- kneecosim DDS Security permissions, generated by `kneecosim security init` from\n"
      "     kTopicAccess in security/security.h. Times are UTC; Fast DDS 2.9 reads them as local\n"
      "     time, so `security init` writes not_before a day early. -->\n"
      "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\"\n"
      "     xsi:noNamespaceSchemaLocation="
      "\"http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd\">\n"
      "  <permissions>\n";
  for (const std::string_view identity : kIdentities) {
    xml += fmt::format(
        "    <grant name=\"kneecosim_{0}\">\n"
        "      <subject_name>{1}</subject_name>\n"
        "      <validity>\n"
        "        <not_before>{2}</not_before>\n"
        "        <not_after>{3}</not_after>\n"
        "      </validity>\n"
        "      <allow_rule>\n"
        "{4}{5}{6}"
        "      </allow_rule>\n"
        "      <default>DENY</default>\n"
        "    </grant>\n",
        identity, XmlEscape(SubjectName(identity)), XmlDateTime(not_before), XmlDateTime(not_after),
        DomainsXml("        "), CriteriaXml("publish", identity, &TopicAccess::publishers),
        CriteriaXml("subscribe", identity, &TopicAccess::subscribers));
  }
  xml += "  </permissions>\n</dds>\n";
  return xml;
}

std::vector<WrittenFile> InitSecurityDir(const fs::path& dir, int validity_days) {
  if (validity_days < 1) {
    throw ConfigError(
        fmt::format("security init: --validity-days {}: it must be at least 1 (default {})",
                    validity_days, kDefaultValidityDays));
  }
  CreateNewFolder(dir);
  RemoveUnlessCommitted cleanup(dir);
  std::vector<WrittenFile> written;
  const auto write = [&](const std::string& name, std::string_view content, mode_t mode,
                         std::string description) {
    WriteNewFile(dir / name, content, mode);
    written.push_back({dir / name, std::move(description)});
  };

  const auto now = std::chrono::system_clock::now();
  const auto not_after = now + std::chrono::days(validity_days);
  const std::string until = XmlDateTime(not_after) + " UTC";

  const pki::EvpPkeyPtr ca_key = pki::GenerateEcKey();
  const pki::X509Ptr ca = pki::IssueCertificate(
      {std::string(kCaCommonName), std::string(kOrganization), std::string(kCountry)}, ca_key.get(),
      nullptr, ca_key.get(), pki::CertificateKind::kAuthority, validity_days);
  write("ca.pem", pki::CertificatePem(ca.get()), kPublicMode,
        fmt::format("identity and permissions CA, {}, valid until {}",
                    pki::Rfc2253String(X509_get_subject_name(ca.get())), until));
  write("ca.key", pki::PrivateKeyPem(ca_key.get()), kPrivateMode,
        "CA private key (mode 0600): needed only to re-sign; keep it off deployed machines");

  for (const std::string_view identity : kIdentities) {
    const pki::EvpPkeyPtr key = pki::GenerateEcKey();
    const pki::X509Ptr certificate =
        pki::IssueCertificate(IdentityName(identity), key.get(), ca.get(), ca_key.get(),
                              pki::CertificateKind::kIdentity, validity_days);
    const std::string subject = pki::Rfc2253String(X509_get_subject_name(certificate.get()));
    if (subject != SubjectName(identity)) {
      throw Error(fmt::format("certificate of {}: subject {} differs from the permissions' {}",
                              identity, subject, SubjectName(identity)));
    }
    const std::string stem(identity);
    write(stem + ".pem", pki::CertificatePem(certificate.get()), kPublicMode,
          fmt::format("certificate {}", subject));
    write(stem + ".key", pki::PrivateKeyPem(key.get()), kPrivateMode,
          fmt::format("private key of {} (mode 0600)", identity));
  }

  const std::string governance = GovernanceXml();
  write("governance.xml", governance, kPublicMode,
        fmt::format("governance: domains 0-{}, topics {}, join and topic access control, "
                    "everything encrypted",
                    kMaxDomainId, kGovernedTopics));
  write("governance.p7s", pki::SignSmime(governance, ca.get(), ca_key.get()), kPublicMode,
        "governance signed by the CA (S/MIME)");
  // One day early: Fast DDS reads these times as local time (see the top of this file).
  const std::string permissions = PermissionsXml(now - std::chrono::days(1), not_after);
  write("permissions.xml", permissions, kPublicMode,
        fmt::format("permissions: one grant per identity, default DENY, valid until {}", until));
  write("permissions.p7s", pki::SignSmime(permissions, ca.get(), ca_key.get()), kPublicMode,
        "permissions signed by the CA (S/MIME)");
  cleanup.Commit();
  return written;
}

std::vector<std::pair<std::string, std::string>> SecurityProperties(const fs::path& dir,
                                                                    const std::string& identity) {
  IdentityBit(identity);  // throws if unknown
  const fs::path folder = fs::absolute(dir).lexically_normal();
  const auto uri = [&](const std::string& name) { return "file://" + (folder / name).string(); };
  const std::string auth = "dds.sec.auth.builtin.PKI-DH.";
  const std::string access = "dds.sec.access.builtin.Access-Permissions.";
  return {
      {"dds.sec.auth.plugin", "builtin.PKI-DH"},
      {auth + "identity_ca", uri("ca.pem")},
      {auth + "identity_certificate", uri(identity + ".pem")},
      {auth + "private_key", uri(identity + ".key")},
      {"dds.sec.access.plugin", "builtin.Access-Permissions"},
      {access + "permissions_ca", uri("ca.pem")},
      {access + "governance", uri("governance.p7s")},
      {access + "permissions", uri("permissions.p7s")},
      {"dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC"},
  };
}

void ValidateSecurityDir(const fs::path& dir, const std::string& identity) {
  IdentityBit(identity);  // throws if unknown
  const std::string_view hint = "`kneecosim security init NEW_FOLDER` writes a complete one";
  std::error_code error;
  if (!fs::is_directory(dir, error)) {
    throw ConfigError(fmt::format("security folder '{}' is not a folder ({})", dir.string(), hint));
  }
  for (const std::string& name : {std::string("ca.pem"), identity + ".pem", identity + ".key",
                                  std::string("governance.p7s"), std::string("permissions.p7s")}) {
    const fs::path path = dir / name;
    const fs::file_status status = fs::status(path, error);
    if (!fs::exists(status)) {
      throw ConfigError(fmt::format(
          "security folder {}: {} is missing; identity {} needs ca.pem, {}.pem, {}.key, "
          "governance.p7s and permissions.p7s ({})",
          dir.string(), name, identity, identity, identity, hint));
    }
    if (!fs::is_regular_file(status)) {
      throw ConfigError(
          fmt::format("security folder {}: {} is not a regular file", dir.string(), name));
    }
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) {
      throw ConfigError(fmt::format("security folder {}: {} is unreadable: {}", dir.string(), name,
                                    std::strerror(errno)));
    }
    ::close(fd);
    if (fs::file_size(path, error) == 0) {
      throw ConfigError(fmt::format("security folder {}: {} is empty", dir.string(), name));
    }
  }
  // The signed permissions carry their XML in clear (S/MIME text). A folder from a `security
  // init` before the per-run partitions allows the run topics in the default partition only,
  // and Fast DDS would refuse this build's run-scoped endpoints as if the role could not use
  // the topic at all.
  const std::string run_partition = fmt::format("<partition>{}</partition>", kRunPartitions[0]);
  std::ifstream permissions(dir / "permissions.p7s");
  const std::string text{std::istreambuf_iterator<char>(permissions), {}};
  if (text.find(run_partition) == std::string::npos) {
    throw ConfigError(fmt::format(
        "security folder {}: permissions.p7s allows no topic in the runs' DDS partitions ({}): "
        "it was made by an older `kneecosim security init`, before each run had a partition of "
        "its own ({})",
        dir.string(), kRunPartitions[0], hint));
  }
}

}  // namespace kneecosim::security
