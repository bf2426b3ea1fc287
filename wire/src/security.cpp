#include "mapalign/wire/security.h"

#include <limits.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <fstream>
#include <memory>
#include <sstream>

#include "mapalign/core.h"

namespace mapalign::wire {
namespace {

constexpr const char* kRoles[] = {"coordinator", "interpreter", "hypothesizer",
                                  "scorer",      "fleet",       "client"};
// Certificates, keys and signed documents are kilobytes; anything beyond this is not one.
constexpr off_t kMaxFileBytes = 1 << 20;

std::unique_ptr<SecurityFiles>& Active() {
  static std::unique_ptr<SecurityFiles> active;
  return active;
}

bool& ParticipantCreated() {
  static bool created = false;
  return created;
}

std::string Absolute(const std::string& path) {
  if (!path.empty() && path[0] == '/') return path;
  char cwd[PATH_MAX] = {0};
  if (!getcwd(cwd, sizeof cwd - 1)) return path;
  return std::string(cwd) + "/" + path;
}

bool IsDirectory(const std::string& path) {
  struct stat st {};
  return stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}

bool Exists(const std::string& path) {
  struct stat st {};
  return stat(path.c_str(), &st) == 0;
}

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

// Reads `path` and checks that it contains `marker` (case-insensitive); throws Error(kInput)
// naming the file and what it should have been otherwise.
void CheckFile(const std::string& path, const std::string& marker, const std::string& what) {
  struct stat st {};
  if (stat(path.c_str(), &st) != 0) {
    throw Error(Error::Kind::kInput, path + ": missing (" + what + ")");
  }
  if (!S_ISREG(st.st_mode)) throw Error(Error::Kind::kInput, path + ": not a file (" + what + ")");
  if (st.st_size == 0) throw Error(Error::Kind::kInput, path + ": empty (" + what + ")");
  if (st.st_size > kMaxFileBytes) {
    throw Error(Error::Kind::kInput, path + ": " + std::to_string(st.st_size) +
                                         " bytes, larger than any " + what + " (1 MiB at most)");
  }
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  if (!in) throw Error(Error::Kind::kInput, path + ": cannot read it (" + what + ")");
  if (Lower(text.str()).find(Lower(marker)) == std::string::npos) {
    throw Error(Error::Kind::kInput, path + ": not " + what + " (no '" + marker + "' in it)");
  }
}

}  // namespace

bool IsSecurityRole(const std::string& role) {
  return std::find(std::begin(kRoles), std::end(kRoles), role) != std::end(kRoles);
}

SecurityFiles ResolveSecurity(const std::string& dir_in, const std::string& role) {
  if (!IsSecurityRole(role)) throw Error(Error::Kind::kInternal, "no security role " + role);
  std::string dir = Absolute(dir_in);
  while (dir.size() > 1 && dir.back() == '/') dir.pop_back();
  if (!IsDirectory(dir)) {
    throw Error(Error::Kind::kInput,
                dir_in +
                    ": not a directory of DDS Security credentials (--secure DIR: see "
                    "configs/secure/make-test-credentials.sh)");
  }
  if (!Exists(dir + "/cert.pem")) {
    if (!IsDirectory(dir + "/" + role)) {
      throw Error(Error::Kind::kInput, dir + "/" + role + ": missing (the " + role + " identity; " +
                                           dir + " holds neither a cert.pem nor a " + role + "/)");
    }
    dir += "/" + role;
  }
  SecurityFiles f;
  f.dir = dir;
  f.identity_ca = dir + "/identity_ca.cert.pem";
  f.certificate = dir + "/cert.pem";
  f.private_key = dir + "/key.pem";
  f.permissions_ca = dir + "/permissions_ca.cert.pem";
  f.governance = dir + "/governance.p7s";
  f.permissions = dir + "/permissions.p7s";
  CheckFile(f.identity_ca, "-----BEGIN CERTIFICATE-----", "a PEM certificate of the identity CA");
  CheckFile(f.certificate, "-----BEGIN CERTIFICATE-----", "a PEM identity certificate");
  CheckFile(f.private_key, "PRIVATE KEY-----", "a PEM private key");
  CheckFile(f.permissions_ca, "-----BEGIN CERTIFICATE-----",
            "a PEM certificate of the permissions CA");
  CheckFile(f.governance, "pkcs7", "a signed governance document (openssl smime -sign)");
  CheckFile(f.permissions, "pkcs7", "a signed permissions document (openssl smime -sign)");
  return f;
}

std::string SecurityConfig(const SecurityFiles& f) {
  auto uri = [](const std::string& path) {
    std::string out = "file:";
    for (char ch : path) {
      if (ch == '&') {
        out += "&amp;";
      } else if (ch == '<') {
        out += "&lt;";
      } else if (ch == '>') {
        out += "&gt;";
      } else {
        out += ch;
      }
    }
    return out;
  };
  // The plugins are Debian's (libddsc0debian), found by their default names.
  return "<CycloneDDS><Domain Id=\"any\"><Security>"
         "<Authentication><IdentityCertificate>" +
         uri(f.certificate) + "</IdentityCertificate><IdentityCA>" + uri(f.identity_ca) +
         "</IdentityCA><PrivateKey>" + uri(f.private_key) +
         "</PrivateKey></Authentication>"
         "<AccessControl><Governance>" +
         uri(f.governance) + "</Governance><PermissionsCA>" + uri(f.permissions_ca) +
         "</PermissionsCA><Permissions>" + uri(f.permissions) +
         "</Permissions></AccessControl>"
         "</Security></Domain></CycloneDDS>";
}

void UseSecurity(const SecurityFiles& files) {
  if (ParticipantCreated()) {
    throw Error(Error::Kind::kInternal, "security turned on after a participant was created");
  }
  Active() = std::make_unique<SecurityFiles>(files);
}

const SecurityFiles* ActiveSecurity() { return Active().get(); }

void EnableSecurity(const std::string& dir, const std::string& role) {
  if (dir.empty()) return;
  UseSecurity(ResolveSecurity(dir, role));
}

// Called by Participant (dds.cpp) before it creates one.
void NoteParticipantCreated() { ParticipantCreated() = true; }

}  // namespace mapalign::wire
