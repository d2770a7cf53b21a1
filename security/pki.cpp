// The OpenSSL side of `kneecosim security init`: keys, certificates, S/MIME signatures.

#include "security/pki.h"

#include <fmt/format.h>
#include <openssl/err.h>
#include <openssl/pem.h>
#include <openssl/rand.h>

#include <array>
#include <climits>

#include "model/errors.h"

namespace kneecosim::security::pki {
namespace {

/// The contents of a memory BIO.
std::string BioContents(BIO* bio) {
  char* data = nullptr;
  const long length = BIO_get_mem_data(bio, &data);
  if (length < 0 || (length > 0 && data == nullptr)) ThrowOpenSslError("BIO_get_mem_data");
  return std::string(data, static_cast<std::size_t>(length));
}

/// A read-only memory BIO over `text` (which must outlive it).
BioPtr MemoryBio(std::string_view text) {
  if (text.size() > static_cast<std::size_t>(INT_MAX)) {
    throw Error(fmt::format("BIO_new_mem_buf: a document of {} bytes is too large", text.size()));
  }
  return BioPtr(
      Check(BIO_new_mem_buf(text.data(), static_cast<int>(text.size())), "BIO_new_mem_buf"));
}

X509NamePtr MakeName(const DistinguishedName& dn) {
  X509NamePtr name(Check(X509_NAME_new(), "X509_NAME_new"));
  // DER order C, O, CN: RFC 2253 prints the last RDN first, so the string reads CN, O, C.
  const std::array<std::pair<const char*, const std::string*>, 3> entries{
      {{"C", &dn.country}, {"O", &dn.organization}, {"CN", &dn.common_name}}};
  for (const auto& [field, value] : entries) {
    Check(X509_NAME_add_entry_by_txt(name.get(), field, MBSTRING_UTF8,
                                     reinterpret_cast<const unsigned char*>(value->c_str()), -1, -1,
                                     0),
          fmt::format("X509_NAME_add_entry_by_txt({}={})", field, *value));
  }
  return name;
}

void AddExtension(X509* certificate, X509V3_CTX* context, int nid, const char* value) {
  X509ExtensionPtr extension(
      Check(X509V3_EXT_conf_nid(nullptr, context, nid, value),
            fmt::format("X509V3_EXT_conf_nid({}, {})", OBJ_nid2sn(nid), value)));
  Check(X509_add_ext(certificate, extension.get(), -1),
        fmt::format("X509_add_ext({})", OBJ_nid2sn(nid)));
}

void SetRandomSerial(X509* certificate) {
  // RFC 5280: positive, at most 20 octets; 16 random octets with the top bit cleared.
  std::array<unsigned char, 16> bytes{};
  Check(RAND_bytes(bytes.data(), static_cast<int>(bytes.size())), "RAND_bytes");
  bytes[0] &= 0x7f;
  BignumPtr serial(
      Check(BN_bin2bn(bytes.data(), static_cast<int>(bytes.size()), nullptr), "BN_bin2bn"));
  Check(BN_to_ASN1_INTEGER(serial.get(), X509_get_serialNumber(certificate)), "BN_to_ASN1_INTEGER");
}

}  // namespace

void ThrowOpenSslError(std::string_view call) {
  std::string queue;
  while (const unsigned long code = ERR_get_error()) {
    std::array<char, 256> text{};
    ERR_error_string_n(code, text.data(), text.size());
    if (!queue.empty()) queue += "; ";
    queue += text.data();
  }
  throw Error(
      fmt::format("{} failed: {}", call, queue.empty() ? "no OpenSSL error reported" : queue));
}

int Check(int result, std::string_view call) {
  if (result <= 0) ThrowOpenSslError(call);
  return result;
}

EvpPkeyPtr GenerateEcKey() {
  return EvpPkeyPtr(
      Check(EVP_PKEY_Q_keygen(nullptr, nullptr, "EC", "P-256"), "EVP_PKEY_Q_keygen(EC, P-256)"));
}

X509Ptr IssueCertificate(const DistinguishedName& subject, EVP_PKEY* subject_key, X509* issuer,
                         EVP_PKEY* issuer_key, CertificateKind kind, int validity_days) {
  if (validity_days <= 0) {
    throw ConfigError(fmt::format("certificate for {}: validity of {} days; it must be at least 1",
                                  subject.common_name, validity_days));
  }
  X509Ptr certificate(Check(X509_new(), "X509_new"));
  X509* cert = certificate.get();
  Check(X509_set_version(cert, X509_VERSION_3), "X509_set_version");
  SetRandomSerial(cert);
  Check(X509_gmtime_adj(X509_getm_notBefore(cert), 0), "X509_gmtime_adj(notBefore)");
  Check(X509_time_adj_ex(X509_getm_notAfter(cert), validity_days, 0, nullptr),
        "X509_time_adj_ex(notAfter)");
  const X509NamePtr name = MakeName(subject);
  Check(X509_set_subject_name(cert, name.get()), "X509_set_subject_name");
  Check(X509_set_issuer_name(cert, issuer != nullptr ? X509_get_subject_name(issuer) : name.get()),
        "X509_set_issuer_name");
  Check(X509_set_pubkey(cert, subject_key), "X509_set_pubkey");

  X509V3_CTX context;
  X509V3_set_ctx_nodb(&context);
  X509V3_set_ctx(&context, issuer != nullptr ? issuer : cert, cert, nullptr, nullptr, 0);
  if (kind == CertificateKind::kAuthority) {
    AddExtension(cert, &context, NID_basic_constraints, "critical,CA:TRUE");
    // digitalSignature too: Fast DDS 2.9 verifies the governance and permissions signatures with
    // PKCS7_verify against the CA as signer, and OpenSSL's S/MIME signing purpose demands it.
    AddExtension(cert, &context, NID_key_usage, "critical,keyCertSign,cRLSign,digitalSignature");
  } else {
    AddExtension(cert, &context, NID_basic_constraints, "critical,CA:FALSE");
    AddExtension(cert, &context, NID_key_usage, "critical,digitalSignature");
  }
  AddExtension(cert, &context, NID_subject_key_identifier, "hash");
  AddExtension(cert, &context, NID_authority_key_identifier, "keyid:always");
  Check(X509_sign(cert, issuer_key, EVP_sha256()), "X509_sign");
  return certificate;
}

std::string Rfc2253String(const X509_NAME* name) {
  BioPtr out(Check(BIO_new(BIO_s_mem()), "BIO_new"));
  if (X509_NAME_print_ex(out.get(), name, 0, XN_FLAG_RFC2253 & ~ASN1_STRFLGS_ESC_MSB) < 0) {
    ThrowOpenSslError("X509_NAME_print_ex");
  }
  return BioContents(out.get());
}

std::string CertificatePem(X509* certificate) {
  BioPtr out(Check(BIO_new(BIO_s_mem()), "BIO_new"));
  Check(PEM_write_bio_X509(out.get(), certificate), "PEM_write_bio_X509");
  return BioContents(out.get());
}

std::string PrivateKeyPem(EVP_PKEY* key) {
  BioPtr out(Check(BIO_new(BIO_s_mem()), "BIO_new"));
  Check(PEM_write_bio_PrivateKey(out.get(), key, nullptr, nullptr, 0, nullptr, nullptr),
        "PEM_write_bio_PrivateKey");
  return BioContents(out.get());
}

std::string SignSmime(std::string_view document, X509* signer, EVP_PKEY* signer_key) {
  constexpr int kFlags = PKCS7_TEXT | PKCS7_DETACHED;
  // Without PKCS7_STREAM, PKCS7_sign consumes its input to compute the digest, and
  // SMIME_write_PKCS7 needs the content again for the detached (multipart/signed) part.
  const BioPtr to_sign = MemoryBio(document);
  const Pkcs7Ptr signature(
      Check(PKCS7_sign(signer, signer_key, nullptr, to_sign.get(), kFlags), "PKCS7_sign"));
  const BioPtr to_write = MemoryBio(document);
  BioPtr out(Check(BIO_new(BIO_s_mem()), "BIO_new"));
  Check(SMIME_write_PKCS7(out.get(), signature.get(), to_write.get(), kFlags), "SMIME_write_PKCS7");
  return BioContents(out.get());
}

X509Ptr ReadCertificate(const std::filesystem::path& path) {
  BioPtr in(Check(BIO_new_file(path.c_str(), "r"), fmt::format("BIO_new_file({})", path.string())));
  return X509Ptr(Check(PEM_read_bio_X509(in.get(), nullptr, nullptr, nullptr),
                       fmt::format("PEM_read_bio_X509({})", path.string())));
}

EvpPkeyPtr ReadPrivateKey(const std::filesystem::path& path) {
  BioPtr in(Check(BIO_new_file(path.c_str(), "r"), fmt::format("BIO_new_file({})", path.string())));
  return EvpPkeyPtr(Check(PEM_read_bio_PrivateKey(in.get(), nullptr, nullptr, nullptr),
                          fmt::format("PEM_read_bio_PrivateKey({})", path.string())));
}

}  // namespace kneecosim::security::pki
