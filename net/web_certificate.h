// The web sender's TLS identity: a self-signed certificate and its private
// key, made on first use in a folder of the user's and kept there, so that a
// phone which trusted it once (or whose user checked its fingerprint) trusts
// it again.  A browser gives a page the camera and the motion sensors only in
// a secure context, so a page served to a phone over the network needs HTTPS.
#pragma once

#include <string>

namespace microsnap::net {

struct WebCertificate {
  std::string certificatePem, keyPem;
  // SHA-256 of the certificate (DER), as browsers show it: "AB:12:...", 32 bytes.
  std::string fingerprint;
  std::string certificatePath, keyPath;
  bool made = false;  // made now (else read from the folder)
};

// The folder a certificate is kept in when the user names none:
// $XDG_CONFIG_HOME/microsnap/web, else $HOME/.config/microsnap/web.  Throws
// std::runtime_error when neither variable is set.
std::string defaultCertificateDir();

// Reads cert.pem and key.pem from `dir`, or, when neither exists, makes the
// folder (mode 0700) and a new pair there (an EC P-256 key, mode 0600; the
// certificate valid for 825 days, for "microsnap" and localhost).  Throws
// std::runtime_error naming the file at fault: one of the two missing, a file
// that is not a regular file, too large, not PEM, a key that does not match
// the certificate, a certificate out of its validity.  A file it cannot use
// is never overwritten: the user decides what to do with it.
WebCertificate loadOrMakeCertificate(const std::string& dir);

}  // namespace microsnap::net
