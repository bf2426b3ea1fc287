// DDS Security for every pipeline process (README "Security"): the files of one identity (an
// "enclave" directory, as make-test-credentials.sh and SROS 2 lay them out) and the Cyclone
// <Security> configuration made from them. UseSecurity before the first Participant turns on
// authentication, access control and encryption for every participant of the process.
#pragma once

#include <string>

namespace mapalign::wire {

// The files of one identity, as absolute paths.
struct SecurityFiles {
  std::string dir;             // the enclave directory
  std::string identity_ca;     // identity_ca.cert.pem: the CA that signs every identity
  std::string certificate;     // cert.pem: this process's identity
  std::string private_key;     // key.pem
  std::string permissions_ca;  // permissions_ca.cert.pem: the CA that signs the documents
  std::string governance;      // governance.p7s (signed)
  std::string permissions;     // permissions.p7s (signed; its grant names cert.pem's subject)
};

// The roles, one per node kind and one for every client command: coordinator, interpreter,
// hypothesizer, scorer, fleet, client (configs/secure/permissions/<role>.xml).
bool IsSecurityRole(const std::string& role);

// The enclave of `role` under `dir`: `dir` itself when it holds a cert.pem, else dir/<role>.
// Throws Error(kInput) naming the first file that is missing, unreadable, empty, too large or
// not what it should be (a PEM certificate, a PEM private key, an S/MIME-signed document).
SecurityFiles ResolveSecurity(const std::string& dir, const std::string& role);

// The <CycloneDDS><Domain><Security> fragment for these files (file: URIs), to be appended to
// the configuration of CYCLONEDDS_URI.
std::string SecurityConfig(const SecurityFiles& files);

// From now on every Participant of this process is created with `files`' identity (its domain
// is created with CYCLONEDDS_URI's configuration plus SecurityConfig). Call before the first
// Participant; throws Error(kInternal) after.
void UseSecurity(const SecurityFiles& files);
// The files given to UseSecurity; null when security is off.
const SecurityFiles* ActiveSecurity();

// `dir` empty: nothing. Else ResolveSecurity(dir, role) then UseSecurity: what every node and
// client does with --secure DIR (or the config's security.dir).
void EnableSecurity(const std::string& dir, const std::string& role);

}  // namespace mapalign::wire
