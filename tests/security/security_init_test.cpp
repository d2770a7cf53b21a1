// `kneecosim security init`: every file is written with the right mode; the certificates chain to
// the CA with CN first in their RFC 2253 subject; the S/MIME documents verify exactly as Fast DDS
// 2.9 verifies them and contain the XML; the permissions grant each identity exactly the topics of
// kTopicAccess; an existing folder is refused; ValidateSecurityDir names the file that is missing.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <openssl/err.h>
#include <openssl/pem.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "model/errors.h"
#include "security/pki.h"
#include "security/security.h"

namespace kneecosim::security {
namespace {

namespace fs = std::filesystem;

std::string ReadFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  EXPECT_TRUE(in) << "cannot read " << path;
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string WithoutCarriageReturns(std::string text) {
  std::erase(text, '\r');
  return text;
}

/// A fresh folder under the temporary directory, removed with everything in it afterwards.
class SecurityInitTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string pattern = (fs::temp_directory_path() / "kneecosim_security_test.XXXXXX").string();
    ASSERT_NE(::mkdtemp(pattern.data()), nullptr) << std::strerror(errno);
    base_ = pattern;
    dir_ = base_ / "keys";
  }
  void TearDown() override {
    std::error_code ignored;
    fs::remove_all(base_, ignored);
  }
  fs::path base_;
  fs::path dir_;
};

std::vector<std::string> ExpectedFiles() {
  std::vector<std::string> files{"ca.pem", "ca.key"};
  for (const std::string_view identity : kIdentities) {
    files.push_back(std::string(identity) + ".pem");
    files.push_back(std::string(identity) + ".key");
  }
  for (const char* name :
       {"governance.xml", "governance.p7s", "permissions.xml", "permissions.p7s"}) {
    files.emplace_back(name);
  }
  return files;
}

mode_t ModeOf(const fs::path& path) {
  struct stat info {};
  EXPECT_EQ(::stat(path.c_str(), &info), 0) << path;
  return info.st_mode & 07777;
}

TEST_F(SecurityInitTest, CreatesEveryFileWithItsMode) {
  const std::vector<WrittenFile> written = InitSecurityDir(dir_);
  const std::vector<std::string> expected = ExpectedFiles();
  ASSERT_EQ(written.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(written[i].path, dir_ / expected[i]);
    EXPECT_FALSE(written[i].description.empty());
    ASSERT_TRUE(fs::is_regular_file(dir_ / expected[i])) << expected[i];
    EXPECT_GT(fs::file_size(dir_ / expected[i]), 0u) << expected[i];
    const bool is_key = expected[i].ends_with(".key");
    EXPECT_EQ(ModeOf(dir_ / expected[i]), is_key ? 0600 : 0644) << expected[i];
  }
  std::set<fs::path> on_disk;
  for (const auto& entry : fs::directory_iterator(dir_)) on_disk.insert(entry.path().filename());
  EXPECT_EQ(on_disk.size(), expected.size()) << "stray files in " << dir_;
  EXPECT_EQ(ModeOf(dir_), 0700);
}

TEST_F(SecurityInitTest, CertificatesVerifyAgainstTheCaWithCnFirst) {
  InitSecurityDir(dir_, 30);
  const pki::X509Ptr ca = pki::ReadCertificate(dir_ / "ca.pem");
  EVP_PKEY* ca_public_key = X509_get0_pubkey(ca.get());
  ASSERT_NE(ca_public_key, nullptr);
  EXPECT_EQ(X509_verify(ca.get(), ca_public_key), 1) << "the CA is not self-signed";
  EXPECT_EQ(X509_check_ca(ca.get()), 1);
  const pki::EvpPkeyPtr ca_key = pki::ReadPrivateKey(dir_ / "ca.key");
  EXPECT_EQ(X509_check_private_key(ca.get(), ca_key.get()), 1);

  pki::X509StorePtr store(X509_STORE_new());
  ASSERT_EQ(X509_STORE_add_cert(store.get(), ca.get()), 1);
  for (const std::string_view name : kIdentities) {
    SCOPED_TRACE(std::string(name));
    const std::string identity(name);
    const pki::X509Ptr certificate = pki::ReadCertificate(dir_ / (identity + ".pem"));
    EXPECT_EQ(X509_verify(certificate.get(), ca_public_key), 1);
    EXPECT_EQ(X509_check_issued(ca.get(), certificate.get()), X509_V_OK);
    pki::X509StoreCtxPtr context(X509_STORE_CTX_new());
    ASSERT_EQ(X509_STORE_CTX_init(context.get(), store.get(), certificate.get(), nullptr), 1);
    EXPECT_EQ(X509_verify_cert(context.get()), 1)
        << X509_verify_cert_error_string(X509_STORE_CTX_get_error(context.get()));
    EXPECT_EQ(X509_check_ca(certificate.get()), 0) << "an identity must not be a CA";
    // Fast DDS accepts only ECDSA-SHA256 or RSA-SHA256 signatures.
    EXPECT_EQ(X509_get_signature_nid(certificate.get()), NID_ecdsa_with_SHA256);
    const pki::EvpPkeyPtr key = pki::ReadPrivateKey(dir_ / (identity + ".key"));
    EXPECT_EQ(X509_check_private_key(certificate.get(), key.get()), 1);
    EXPECT_EQ(EVP_PKEY_get_base_id(key.get()), EVP_PKEY_EC);

    // The string Fast DDS derives from the certificate and looks up in the permissions.
    const std::string subject = pki::Rfc2253String(X509_get_subject_name(certificate.get()));
    EXPECT_EQ(subject, "CN=" + identity + ",O=kneecosim,C=AT");
    EXPECT_EQ(subject, SubjectName(identity));
    EXPECT_EQ(subject.rfind("CN=" + identity + ",", 0), 0u) << subject;

    const ASN1_TIME* not_after = X509_get0_notAfter(certificate.get());
    EXPECT_GT(X509_cmp_time(not_after, nullptr), 0) << "already expired";
    int days = 0, seconds = 0;
    ASSERT_EQ(ASN1_TIME_diff(&days, &seconds, nullptr, not_after), 1);
    EXPECT_TRUE(days == 29 || days == 30) << days;
  }
}

/// Verifies `p7s` exactly as Fast DDS 2.9.1 does (PKCS7_verify with the CA in an X509_STORE,
/// PKCS7_TEXT) and returns the signed content; fails the test if it does not verify.
std::string VerifiedContent(const fs::path& p7s, const fs::path& ca_pem) {
  const pki::X509Ptr ca = pki::ReadCertificate(ca_pem);
  pki::X509StorePtr store(X509_STORE_new());
  EXPECT_EQ(X509_STORE_add_cert(store.get(), ca.get()), 1);
  pki::BioPtr in(BIO_new_file(p7s.c_str(), "r"));
  EXPECT_NE(in, nullptr);
  if (in == nullptr) return "";
  BIO* content = nullptr;
  pki::Pkcs7Ptr signature(SMIME_read_PKCS7(in.get(), &content));
  pki::BioPtr content_owner(content);
  EXPECT_NE(signature, nullptr) << p7s << " is not S/MIME";
  EXPECT_NE(content, nullptr) << p7s << " is not a detached signature";
  if (signature == nullptr || content == nullptr) return "";
  EXPECT_TRUE(PKCS7_type_is_signed(signature.get()));
  pki::BioPtr out(BIO_new(BIO_s_mem()));
  if (PKCS7_verify(signature.get(), nullptr, store.get(), content, out.get(), PKCS7_TEXT) != 1) {
    ADD_FAILURE() << p7s << " does not verify with " << ca_pem << ": "
                  << ERR_error_string(ERR_get_error(), nullptr);
    return "";
  }
  char* data = nullptr;
  const long length = BIO_get_mem_data(out.get(), &data);
  return std::string(data, static_cast<std::size_t>(length));
}

TEST_F(SecurityInitTest, SignedDocumentsVerifyWithTheCaAndContainTheXml) {
  InitSecurityDir(dir_);
  for (const char* stem : {"governance", "permissions"}) {
    SCOPED_TRACE(stem);
    const std::string p7s = ReadFile(dir_ / (std::string(stem) + ".p7s"));
    EXPECT_NE(p7s.find("Content-Type: multipart/signed"), std::string::npos);
    EXPECT_NE(p7s.find("Content-Type: text/plain"), std::string::npos) << "not signed as -text";
    const std::string content =
        VerifiedContent(dir_ / (std::string(stem) + ".p7s"), dir_ / "ca.pem");
    EXPECT_EQ(WithoutCarriageReturns(content), ReadFile(dir_ / (std::string(stem) + ".xml")));
  }
  EXPECT_EQ(ReadFile(dir_ / "governance.xml"), GovernanceXml());
}

TEST_F(SecurityInitTest, DocumentsDoNotVerifyWithAnotherCa) {
  InitSecurityDir(dir_);
  InitSecurityDir(base_ / "other");
  const pki::X509Ptr other_ca = pki::ReadCertificate(base_ / "other" / "ca.pem");
  pki::X509StorePtr store(X509_STORE_new());
  ASSERT_EQ(X509_STORE_add_cert(store.get(), other_ca.get()), 1);
  pki::BioPtr in(BIO_new_file((dir_ / "permissions.p7s").c_str(), "r"));
  ASSERT_NE(in, nullptr);
  BIO* content = nullptr;
  pki::Pkcs7Ptr signature(SMIME_read_PKCS7(in.get(), &content));
  pki::BioPtr content_owner(content);
  ASSERT_NE(signature, nullptr);
  pki::BioPtr out(BIO_new(BIO_s_mem()));
  EXPECT_NE(PKCS7_verify(signature.get(), nullptr, store.get(), content, out.get(), PKCS7_TEXT), 1);
  ERR_clear_error();
  const pki::X509Ptr certificate = pki::ReadCertificate(dir_ / "crank.pem");
  EXPECT_NE(X509_verify(certificate.get(), X509_get0_pubkey(other_ca.get())), 1);
  ERR_clear_error();
}

TEST_F(SecurityInitTest, GovernanceProtectsEverything) {
  const std::string xml = GovernanceXml();
  for (const char* element : {
           "<allow_unauthenticated_participants>false</allow_unauthenticated_participants>",
           "<enable_join_access_control>true</enable_join_access_control>",
           "<discovery_protection_kind>ENCRYPT</discovery_protection_kind>",
           "<liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>",
           "<rtps_protection_kind>ENCRYPT</rtps_protection_kind>",
           "<topic_expression>kneecosim/*</topic_expression>",
           "<enable_discovery_protection>true</enable_discovery_protection>",
           "<enable_liveliness_protection>true</enable_liveliness_protection>",
           "<enable_read_access_control>true</enable_read_access_control>",
           "<enable_write_access_control>true</enable_write_access_control>",
           "<metadata_protection_kind>ENCRYPT</metadata_protection_kind>",
           "<data_protection_kind>ENCRYPT</data_protection_kind>",
           "<min>0</min>",
           "<max>232</max>",
       }) {
    EXPECT_NE(xml.find(element), std::string::npos) << element;
  }
}

/// The text of every <tag>...</tag> inside `xml`.
std::vector<std::string> Elements(const std::string& xml, const std::string& tag) {
  std::vector<std::string> found;
  const std::string open = "<" + tag + ">", close = "</" + tag + ">";
  for (std::size_t at = xml.find(open); at != std::string::npos; at = xml.find(open, at)) {
    const std::size_t begin = at + open.size();
    const std::size_t end = xml.find(close, begin);
    if (end == std::string::npos) break;
    found.push_back(xml.substr(begin, end - begin));
    at = end + close.size();
  }
  return found;
}

/// The grant of `identity` in the permissions document.
std::string GrantOf(const std::string& permissions, const std::string& identity) {
  const std::string open = "<grant name=\"kneecosim_" + identity + "\">";
  const std::size_t begin = permissions.find(open);
  if (begin == std::string::npos) return "";
  return permissions.substr(begin, permissions.find("</grant>", begin) - begin);
}

/// The topics of every <publish> (or <subscribe>) criteria of `grant`, sorted.
std::vector<std::string> TopicsOf(const std::string& grant, const std::string& action) {
  std::vector<std::string> topics;
  for (const std::string& section : Elements(grant, action)) {
    for (std::string& topic : Elements(section, "topic")) topics.push_back(std::move(topic));
  }
  std::sort(topics.begin(), topics.end());
  return topics;
}

std::vector<std::string> Sorted(std::vector<std::string> names) {
  std::sort(names.begin(), names.end());
  return names;
}

/// For each criteria of `action` in `grant`: its partitions, joined by ',' ("" if it names
/// none, the default partition), keyed by each of its topics.
std::map<std::string, std::string> PartitionsOf(const std::string& grant,
                                                const std::string& action) {
  std::map<std::string, std::string> partitions;
  for (const std::string& section : Elements(grant, action)) {
    std::string joined;
    for (const std::string& partition : Elements(section, "partition")) {
      joined += (joined.empty() ? "" : ",") + partition;
    }
    for (const std::string& topic : Elements(section, "topic")) partitions[topic] = joined;
  }
  return partitions;
}

/// Seconds since the epoch of an xs:dateTime written as UTC.
std::time_t ParseUtc(const std::string& text) {
  std::tm time{};
  std::istringstream in(text);
  in >> std::get_time(&time, "%Y-%m-%dT%H:%M:%S");
  EXPECT_FALSE(in.fail()) << text;
  return ::timegm(&time);
}

TEST_F(SecurityInitTest, PermissionsGrantEachIdentityExactlyItsTopics) {
  InitSecurityDir(dir_);
  const std::string permissions = ReadFile(dir_ / "permissions.xml");
  EXPECT_EQ(Elements(permissions, "subject_name").size(), kIdentities.size()) << "one grant each";
  const std::time_t now = std::time(nullptr);
  for (const std::string_view name : kIdentities) {
    SCOPED_TRACE(std::string(name));
    const std::string identity(name);
    const std::string grant = GrantOf(permissions, identity);
    ASSERT_FALSE(grant.empty());
    const pki::X509Ptr certificate = pki::ReadCertificate(dir_ / (identity + ".pem"));
    EXPECT_EQ(
        Elements(grant, "subject_name"),
        std::vector<std::string>{pki::Rfc2253String(X509_get_subject_name(certificate.get()))});
    EXPECT_EQ(Elements(grant, "default"), std::vector<std::string>{"DENY"});
    EXPECT_EQ(Elements(grant, "deny_rule").size(), 0u);
    EXPECT_EQ(TopicsOf(grant, "publish"), Sorted(PublishTopics(identity)));
    EXPECT_EQ(TopicsOf(grant, "subscribe"), Sorted(SubscribeTopics(identity)));
    EXPECT_EQ(Elements(grant, "relay").size(), 0u);
    const std::vector<std::string> not_before = Elements(grant, "not_before");
    const std::vector<std::string> not_after = Elements(grant, "not_after");
    ASSERT_EQ(not_before.size(), 1u);
    ASSERT_EQ(not_after.size(), 1u);
    EXPECT_LE(ParseUtc(not_before[0]), now - 23 * 3600) << "must hold in every time zone";
    EXPECT_GE(ParseUtc(not_after[0]), now + (kDefaultValidityDays - 1) * 86400LL);
  }

  // What each identity may write and read is what the topic table (dds/topics.h) gives it,
  // in the table's order; the observer reads every kneecosim topic through one pattern.
  for (std::size_t i = 0; i + 1 < kIdentities.size(); ++i) {
    std::vector<std::string> writes, reads;
    for (const topics::Topic& topic : topics::kTopics) {
      if ((topic.writers & (IdentitySet{1} << i)) != 0) writes.emplace_back(topic.name);
      if ((topic.readers & (IdentitySet{1} << i)) != 0) reads.emplace_back(topic.name);
    }
    const std::string identity(kIdentities[i]);
    EXPECT_EQ(TopicsOf(GrantOf(permissions, identity), "publish"), Sorted(writes)) << identity;
    EXPECT_EQ(TopicsOf(GrantOf(permissions, identity), "subscribe"), Sorted(reads)) << identity;
    // A run-scoped topic is allowed in the runs' partitions only, a handshake topic in the
    // default partition only (the nodes open them so: dds/bus.cpp).
    for (const std::string action : {"publish", "subscribe"}) {
      for (const auto& [topic, partitions] : PartitionsOf(GrantOf(permissions, identity), action)) {
        const topics::Topic* row = topics::FindTopic(topic);
        ASSERT_NE(row, nullptr) << topic;
        EXPECT_EQ(partitions, row->run_scoped ? "kneecosim/run/*,kneecosim/joining" : "")
            << identity << " " << action << " " << topic;
      }
    }
  }
  EXPECT_EQ(PartitionsOf(GrantOf(permissions, "observer"), "subscribe"),
            (std::map<std::string, std::string>{{std::string(kGovernedTopics), "*"}}));
  EXPECT_EQ(TopicsOf(GrantOf(permissions, "observer"), "publish"), std::vector<std::string>{});
  EXPECT_EQ(TopicsOf(GrantOf(permissions, "observer"), "subscribe"),
            std::vector<std::string>{std::string(kGovernedTopics)});
  // Every state topic has exactly one writer.
  for (const topics::TopicId id : {topics::TopicId::kLeftLegState, topics::TopicId::kRightLegState,
                                   topics::TopicId::kCrankState}) {
    int writers = 0;
    for (const std::string_view identity : kIdentities) {
      const std::vector<std::string> published = PublishTopics(identity);
      writers +=
          static_cast<int>(std::count(published.begin(), published.end(), topics::TopicName(id)));
    }
    EXPECT_EQ(writers, 1) << topics::TopicName(id);
  }
}

TEST_F(SecurityInitTest, AnExistingFolderIsRefused) {
  fs::create_directory(dir_);
  std::ofstream(dir_ / "mine.txt") << "keep me";
  try {
    InitSecurityDir(dir_);
    FAIL() << "no ConfigError";
  } catch (const ConfigError& error) {
    const std::string message = error.what();
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    EXPECT_NE(message.find(dir_.string()), std::string::npos) << message;
    EXPECT_NE(message.find("already exists"), std::string::npos) << message;
  }
  EXPECT_EQ(ReadFile(dir_ / "mine.txt"), "keep me");
  EXPECT_EQ(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()), 1);
}

TEST_F(SecurityInitTest, ABadValidityCreatesNothing) {
  EXPECT_THROW(InitSecurityDir(dir_, 0), ConfigError);
  EXPECT_FALSE(fs::exists(dir_));
}

std::string ValidationError(const fs::path& dir, const std::string& identity) {
  try {
    ValidateSecurityDir(dir, identity);
  } catch (const ConfigError& error) {
    const std::string message = error.what();
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    return message;
  }
  return "";
}

TEST_F(SecurityInitTest, ValidateSecurityDirNamesTheMissingFile) {
  InitSecurityDir(dir_);
  for (const std::string_view identity : kIdentities) {
    EXPECT_NO_THROW(ValidateSecurityDir(dir_, std::string(identity))) << identity;
  }
  fs::remove(dir_ / "crank.key");
  const std::string missing_key = ValidationError(dir_, "crank");
  EXPECT_NE(missing_key.find("crank.key"), std::string::npos) << missing_key;
  EXPECT_NE(missing_key.find("missing"), std::string::npos) << missing_key;
  EXPECT_NO_THROW(ValidateSecurityDir(dir_, "left_leg")) << "left_leg needs no crank.key";

  fs::remove(dir_ / "permissions.p7s");
  const std::string missing_permissions = ValidationError(dir_, "left_leg");
  EXPECT_NE(missing_permissions.find("permissions.p7s"), std::string::npos) << missing_permissions;

  const std::string unknown = ValidationError(dir_, "pedal");
  EXPECT_NE(unknown.find("pedal"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("left_leg, right_leg, crank, orchestrator, observer"), std::string::npos)
      << unknown;

  const std::string no_folder = ValidationError(base_ / "nowhere", "crank");
  EXPECT_NE(no_folder.find("nowhere"), std::string::npos) << no_folder;
}

TEST_F(SecurityInitTest, ValidateSecurityDirRefusesPermissionsWithoutTheRunPartitions) {
  InitSecurityDir(dir_);
  // What an older `security init` wrote: the same grants with no <partitions>.
  std::string permissions = ReadFile(dir_ / "permissions.p7s");
  for (std::size_t at; (at = permissions.find("<partitions>")) != std::string::npos;) {
    permissions.erase(at, permissions.find("</partitions>", at) + 13 - at);
  }
  fs::remove(dir_ / "permissions.p7s");
  std::ofstream(dir_ / "permissions.p7s") << permissions;
  const std::string message = ValidationError(dir_, "crank");
  EXPECT_NE(message.find("permissions.p7s"), std::string::npos) << message;
  EXPECT_NE(message.find("kneecosim/run/*"), std::string::npos) << message;
  EXPECT_NE(message.find("kneecosim security init NEW_FOLDER"), std::string::npos) << message;
  EXPECT_EQ(message.find('\n'), std::string::npos) << message;
}

TEST_F(SecurityInitTest, ValidateSecurityDirNamesAnUnreadableFile) {
  if (::geteuid() == 0) GTEST_SKIP() << "root reads files whatever their mode";
  InitSecurityDir(dir_);
  fs::permissions(dir_ / "left_leg.key", fs::perms::none);
  const std::string message = ValidationError(dir_, "left_leg");
  EXPECT_NE(message.find("left_leg.key"), std::string::npos) << message;
  EXPECT_NE(message.find("unreadable"), std::string::npos) << message;
}

TEST_F(SecurityInitTest, SecurityPropertiesEnableTheBuiltinPlugins) {
  const fs::path folder = fs::absolute(dir_);
  const auto properties = SecurityProperties(dir_, "orchestrator");
  const std::vector<std::pair<std::string, std::string>> expected{
      {"dds.sec.auth.plugin", "builtin.PKI-DH"},
      {"dds.sec.auth.builtin.PKI-DH.identity_ca", "file://" + (folder / "ca.pem").string()},
      {"dds.sec.auth.builtin.PKI-DH.identity_certificate",
       "file://" + (folder / "orchestrator.pem").string()},
      {"dds.sec.auth.builtin.PKI-DH.private_key",
       "file://" + (folder / "orchestrator.key").string()},
      {"dds.sec.access.plugin", "builtin.Access-Permissions"},
      {"dds.sec.access.builtin.Access-Permissions.permissions_ca",
       "file://" + (folder / "ca.pem").string()},
      {"dds.sec.access.builtin.Access-Permissions.governance",
       "file://" + (folder / "governance.p7s").string()},
      {"dds.sec.access.builtin.Access-Permissions.permissions",
       "file://" + (folder / "permissions.p7s").string()},
      {"dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC"},
  };
  EXPECT_EQ(properties, expected);
  EXPECT_EQ(properties[1].second.rfind("file:///", 0), 0u) << "file:// + an absolute path";
  EXPECT_THROW(SecurityProperties(dir_, "pedal"), ConfigError);
}

TEST(SecurityTable, IdentityBitsFollowTheIdentityList) {
  for (std::size_t i = 0; i < kIdentities.size(); ++i) {
    EXPECT_EQ(IdentityBit(kIdentities[i]), IdentitySet{1} << i);
  }
  EXPECT_THROW(IdentityBit("Left_Leg"), ConfigError);
  // Every topic is governed, and every row has someone to use it.
  for (const TopicAccess& row : kTopicAccess) {
    EXPECT_EQ(row.topic.rfind("kneecosim/", 0), 0u) << row.topic;
    EXPECT_NE(row.publishers | row.subscribers, kNobody) << row.topic;
  }
}

}  // namespace
}  // namespace kneecosim::security
