#include "touchshell/web/tls_identity.h"

#include <arpa/inet.h>
#include <fmt/format.h>
#include <gnutls/crypto.h>
#include <gnutls/gnutls.h>
#include <gnutls/x509.h>
#include <sys/stat.h>

#include <ctime>
#include <fstream>
#include <memory>
#include <sstream>

#include "touchshell/core/atomic_file.h"

namespace touchshell::web {
namespace {

struct CertificateDeleter {
  void operator()(gnutls_x509_crt_int* c) const { gnutls_x509_crt_deinit(c); }
};
struct KeyDeleter {
  void operator()(gnutls_x509_privkey_int* k) const { gnutls_x509_privkey_deinit(k); }
};
using Certificate = std::unique_ptr<gnutls_x509_crt_int, CertificateDeleter>;
using Key = std::unique_ptr<gnutls_x509_privkey_int, KeyDeleter>;

std::string hex_colons(const unsigned char* bytes, size_t n) {
  std::string out;
  for (size_t i = 0; i < n; ++i) out += fmt::format("{}{:02X}", i ? ":" : "", bytes[i]);
  return out;
}

std::string exported(gnutls_datum_t& d) {
  std::string out(reinterpret_cast<const char*>(d.data), d.size);
  gnutls_free(d.data);
  return out;
}

Status failed(int code, const std::string& what) {
  if (code >= 0) return {};
  return make_error(fmt::format("tls: {}: {}", what, gnutls_strerror(code)));
}

Result<std::string> read_text(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return make_error(fmt::format("tls: cannot read {}", file.string()));
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

Result<TlsIdentity> make_identity(const std::vector<std::string>& names, const std::vector<std::string>& addresses) {
  gnutls_x509_privkey_t raw_key = nullptr;
  gnutls_x509_crt_t raw_certificate = nullptr;
  if (auto s = failed(gnutls_x509_privkey_init(&raw_key), "a key"); !s) return s.error();
  Key key(raw_key);
  if (auto s = failed(gnutls_x509_crt_init(&raw_certificate), "a certificate"); !s) return s.error();
  Certificate certificate(raw_certificate);
  if (auto s = failed(gnutls_x509_privkey_generate(key.get(), GNUTLS_PK_ECDSA, GNUTLS_CURVE_TO_BITS(GNUTLS_ECC_CURVE_SECP256R1), 0), "making the key"); !s) {
    return s.error();
  }
  unsigned char serial[16];
  if (auto s = failed(gnutls_rnd(GNUTLS_RND_NONCE, serial, sizeof serial), "a serial number"); !s) return s.error();
  serial[0] &= 0x7f;  // positive
  const std::string common_name = names.empty() ? "touchshell" : names.front();
  const time_t now = std::time(nullptr);
  int code = gnutls_x509_crt_set_version(certificate.get(), 3);
  if (code >= 0) code = gnutls_x509_crt_set_serial(certificate.get(), serial, sizeof serial);
  if (code >= 0) code = gnutls_x509_crt_set_activation_time(certificate.get(), now - 24 * 3600);  // a clock a day behind still accepts it
  if (code >= 0) code = gnutls_x509_crt_set_expiration_time(certificate.get(), now + 10L * 365 * 24 * 3600);
  if (code >= 0) {
    code = gnutls_x509_crt_set_dn_by_oid(certificate.get(), GNUTLS_OID_X520_COMMON_NAME, 0, common_name.data(), static_cast<unsigned>(common_name.size()));
  }
  if (code >= 0) code = gnutls_x509_crt_set_key(certificate.get(), key.get());
  for (const std::string& name : names) {
    if (code >= 0) code = gnutls_x509_crt_set_subject_alt_name(certificate.get(), GNUTLS_SAN_DNSNAME, name.data(), static_cast<unsigned>(name.size()), GNUTLS_FSAN_APPEND);
  }
  for (const std::string& address : addresses) {
    unsigned char bytes[16];
    unsigned size = 0;
    if (inet_pton(AF_INET, address.c_str(), bytes) == 1) {
      size = 4;
    } else if (inet_pton(AF_INET6, address.c_str(), bytes) == 1) {
      size = 16;
    } else {
      return make_error(fmt::format("tls: '{}' is not an IP address", address));
    }
    if (code >= 0) code = gnutls_x509_crt_set_subject_alt_name(certificate.get(), GNUTLS_SAN_IPADDRESS, bytes, size, GNUTLS_FSAN_APPEND);
  }
  if (code >= 0) code = gnutls_x509_crt_set_basic_constraints(certificate.get(), 0, -1);
  if (code >= 0) code = gnutls_x509_crt_set_key_usage(certificate.get(), GNUTLS_KEY_DIGITAL_SIGNATURE);
  if (code >= 0) code = gnutls_x509_crt_set_key_purpose_oid(certificate.get(), GNUTLS_KP_TLS_WWW_SERVER, 0);
  if (code >= 0) code = gnutls_x509_crt_sign2(certificate.get(), certificate.get(), key.get(), GNUTLS_DIG_SHA256, 0);
  if (auto s = failed(code, "making the certificate"); !s) return s.error();
  gnutls_datum_t pem{};
  if (auto s = failed(gnutls_x509_crt_export2(certificate.get(), GNUTLS_X509_FMT_PEM, &pem), "writing the certificate"); !s) return s.error();
  const std::string certificate_pem = exported(pem);
  if (auto s = failed(gnutls_x509_privkey_export2(key.get(), GNUTLS_X509_FMT_PEM, &pem), "writing the key"); !s) return s.error();
  auto identity = describe_certificate(certificate_pem);
  if (!identity) return identity;
  identity->key_pem = exported(pem);
  identity->made = true;
  return identity;
}

}  // namespace

bool reachable_from_network(const std::string& bind) {
  unsigned char bytes[16];
  if (inet_pton(AF_INET, bind.c_str(), bytes) == 1) return bytes[0] != 127;
  if (inet_pton(AF_INET6, bind.c_str(), bytes) == 1) return bind != "::1";
  return true;
}

Result<TlsIdentity> describe_certificate(const std::string& certificate_pem) {
  gnutls_x509_crt_t raw = nullptr;
  if (auto s = failed(gnutls_x509_crt_init(&raw), "a certificate"); !s) return s.error();
  Certificate certificate(raw);
  const gnutls_datum_t pem{reinterpret_cast<unsigned char*>(const_cast<char*>(certificate_pem.data())), static_cast<unsigned>(certificate_pem.size())};
  if (auto s = failed(gnutls_x509_crt_import(certificate.get(), &pem, GNUTLS_X509_FMT_PEM), "reading the certificate"); !s) return s.error();
  unsigned char digest[32];
  size_t size = sizeof digest;
  if (auto s = failed(gnutls_x509_crt_get_fingerprint(certificate.get(), GNUTLS_DIG_SHA256, digest, &size), "its fingerprint"); !s) return s.error();
  TlsIdentity identity;
  identity.certificate_pem = certificate_pem;
  identity.fingerprint = hex_colons(digest, size);
  size = sizeof digest;
  if (auto s = failed(gnutls_x509_crt_get_key_id(certificate.get(), GNUTLS_KEYID_USE_SHA256, digest, &size), "its key's id"); !s) return s.error();
  const gnutls_datum_t id{digest, static_cast<unsigned>(size)};
  gnutls_datum_t base64{};
  if (auto s = failed(gnutls_base64_encode2(&id, &base64), "its key's pin"); !s) return s.error();
  identity.spki_sha256_base64 = exported(base64);
  return identity;
}

Result<TlsIdentity> load_or_make_tls_identity(const std::filesystem::path& folder, const std::vector<std::string>& names,
                                               const std::vector<std::string>& addresses) {
  const auto certificate_file = folder / "certificate.pem";
  const auto key_file = folder / "key.pem";
  std::error_code ec;
  const bool have_certificate = std::filesystem::exists(certificate_file, ec), have_key = std::filesystem::exists(key_file, ec);
  if (have_certificate && have_key) {
    auto certificate = read_text(certificate_file);
    if (!certificate) return certificate.error();
    auto key = read_text(key_file);
    if (!key) return key.error();
    auto identity = describe_certificate(*certificate);
    if (!identity) return make_error(fmt::format("{} ({}; remove it and {} to make a new pair)", identity.error().message, certificate_file.string(), key_file.string()));
    if (key->find("PRIVATE KEY") == std::string::npos) return make_error(fmt::format("tls: {} is not a PEM private key", key_file.string()));
    identity->key_pem = std::move(*key);
    return identity;
  }
  if (have_certificate != have_key) {
    return make_error(fmt::format("tls: {} is there without {}; remove it to make a new pair", (have_certificate ? certificate_file : key_file).string(),
                                  (have_certificate ? key_file : certificate_file).string()));
  }
  std::filesystem::create_directories(folder, ec);
  if (ec) return make_error(fmt::format("tls: cannot make {}: {}", folder.string(), ec.message()));
  if (chmod(folder.c_str(), 0700) != 0) return make_error(fmt::format("tls: cannot make {} private", folder.string()));
  auto identity = make_identity(names, addresses);
  if (!identity) return identity;
  // The key first: a certificate alone is an error at the next boot, not a silent new pair.
  if (auto s = write_file_atomically(key_file, identity->key_pem); !s) return s.error();
  if (auto s = write_file_atomically(certificate_file, identity->certificate_pem); !s) return s.error();
  return identity;
}

}  // namespace touchshell::web
