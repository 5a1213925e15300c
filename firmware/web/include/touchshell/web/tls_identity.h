#pragma once
// The box's own TLS identity: a key and a self-signed certificate made on its first boot,
// kept in the state folder, and the certificate's fingerprint, which the instructor checks
// once against the projector's setup screen (docs/api.md, "Security").

#include <filesystem>
#include <string>
#include <vector>

#include "touchshell/core/result.h"

namespace touchshell::web {

struct TlsIdentity {
  std::string certificate_pem, key_pem;
  std::string fingerprint;  // SHA-256 of the certificate, "AB:CD:...", as browsers show it
  std::string spki_sha256_base64;  // of its public key, for pinning (Chromium's --ignore-certificate-errors-spki-list)
  bool made = false;        // made now, not read
};

// Whether others than this machine can reach a server bound to `bind` (not a loopback
// address): then it speaks TLS unless the board says otherwise, and the first password
// needs the setup code.
bool reachable_from_network(const std::string& bind);

// Reads FOLDER/certificate.pem and FOLDER/key.pem, or makes both when neither is there
// (ECDSA P-256, valid ten years, with `names` and `addresses` as its subject's alternative
// names; the first name is its common name). The folder is made private (0700). One file
// without the other, or a file that does not parse, is an error naming it.
Result<TlsIdentity> load_or_make_tls_identity(const std::filesystem::path& folder, const std::vector<std::string>& names,
                                               const std::vector<std::string>& addresses);

// The fingerprint and key pin of a PEM certificate. Pure.
Result<TlsIdentity> describe_certificate(const std::string& certificate_pem);

}  // namespace touchshell::web
