#pragma once
/// @file
/// Internal to security/ and its tests: RAII owners of the OpenSSL objects kneecosim uses and the
/// few PKI operations `kneecosim security init` needs: EC P-256 keys, X.509 v3 certificates signed
/// with ECDSA-SHA256, and detached S/MIME signatures (`openssl smime -sign -text`).
///
/// Every failing OpenSSL call throws kneecosim::Error whose message names the call and carries the
/// OpenSSL error queue (ERR_get_error), e.g. "X509_sign failed: error:...".

#include <openssl/bio.h>
#include <openssl/bn.h>
#include <openssl/evp.h>
#include <openssl/pkcs7.h>
#include <openssl/x509.h>
#include <openssl/x509v3.h>

#include <filesystem>
#include <memory>
#include <string>
#include <string_view>

namespace kneecosim::security::pki {

/// A unique_ptr deleter calling the OpenSSL free function `Free`.
template <auto Free>
struct Deleter {
  template <class T>
  void operator()(T* pointer) const {
    Free(pointer);
  }
};
using EvpPkeyPtr = std::unique_ptr<EVP_PKEY, Deleter<&EVP_PKEY_free>>;
using X509Ptr = std::unique_ptr<X509, Deleter<&X509_free>>;
using X509NamePtr = std::unique_ptr<X509_NAME, Deleter<&X509_NAME_free>>;
using X509ExtensionPtr = std::unique_ptr<X509_EXTENSION, Deleter<&X509_EXTENSION_free>>;
using X509StorePtr = std::unique_ptr<X509_STORE, Deleter<&X509_STORE_free>>;
using X509StoreCtxPtr = std::unique_ptr<X509_STORE_CTX, Deleter<&X509_STORE_CTX_free>>;
using BioPtr = std::unique_ptr<BIO, Deleter<&BIO_free_all>>;
using BignumPtr = std::unique_ptr<BIGNUM, Deleter<&BN_free>>;
using Pkcs7Ptr = std::unique_ptr<PKCS7, Deleter<&PKCS7_free>>;

/// Throws Error("`call` failed: <every entry of the OpenSSL error queue>") and clears the queue.
[[noreturn]] void ThrowOpenSslError(std::string_view call);

/// `pointer` if it is not null; otherwise throws naming `call`.
template <class T>
T* Check(T* pointer, std::string_view call) {
  if (pointer == nullptr) ThrowOpenSslError(call);
  return pointer;
}
/// `result` if it is positive (OpenSSL's success convention); otherwise throws naming `call`.
int Check(int result, std::string_view call);

/// The three attributes of every kneecosim distinguished name.
struct DistinguishedName {
  std::string common_name;   ///< CN
  std::string organization;  ///< O
  std::string country;       ///< C, two letters
};

/// A new EC key pair on the prime256v1 (NIST P-256) curve.
EvpPkeyPtr GenerateEcKey();

/// What a certificate is for.
enum class CertificateKind {
  kAuthority,  ///< CA:TRUE; signs certificates and (S/MIME) the governance and permissions
  kIdentity,   ///< CA:FALSE; a DomainParticipant's identity (digitalSignature only)
};

/// An X.509 v3 certificate for `subject` / `subject_key`, valid from now for `validity_days`,
/// with a random 127-bit serial number, signed with ECDSA-SHA256 by `issuer_key`. `issuer` is the
/// issuer's certificate, or nullptr for a self-signed certificate (then `issuer_key` must be
/// `subject_key`). The subject is encoded C, O, CN so that its RFC 2253 string, which is what
/// Fast DDS compares with a permissions grant, reads "CN=..., O=..., C=..." (CN first).
X509Ptr IssueCertificate(const DistinguishedName& subject, EVP_PKEY* subject_key, X509* issuer,
                         EVP_PKEY* issuer_key, CertificateKind kind, int validity_days);

/// `name` as RFC 2253 prints it, exactly as Fast DDS's PKI-DH plugin does
/// (X509_NAME_print_ex with XN_FLAG_RFC2253 & ~ASN1_STRFLGS_ESC_MSB), e.g. "CN=a,O=b,C=AT".
std::string Rfc2253String(const X509_NAME* name);

/// `certificate` in PEM ("-----BEGIN CERTIFICATE-----").
std::string CertificatePem(X509* certificate);
/// `key` as unencrypted PKCS#8 PEM ("-----BEGIN PRIVATE KEY-----").
std::string PrivateKeyPem(EVP_PKEY* key);

/// The S/MIME message `openssl smime -sign -text -signer CERT -inkey KEY` writes: a detached
/// PKCS#7 signature (PKCS7_TEXT | PKCS7_DETACHED) over `document` as text/plain, the signer's
/// certificate included. This is what Fast DDS's Access-Permissions plugin verifies.
std::string SignSmime(std::string_view document, X509* signer, EVP_PKEY* signer_key);

/// The first certificate in the PEM file `path`.
X509Ptr ReadCertificate(const std::filesystem::path& path);
/// The unencrypted private key in the PEM file `path`.
EvpPkeyPtr ReadPrivateKey(const std::filesystem::path& path);

}  // namespace kneecosim::security::pki
