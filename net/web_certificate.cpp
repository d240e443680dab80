#include "net/web_certificate.h"

#include <fcntl.h>
#include <openssl/bio.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/rand.h>
#include <openssl/x509.h>
#include <openssl/x509v3.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <memory>
#include <stdexcept>

#include "net/file_read.h"

namespace microsnap::net {

namespace {

constexpr std::size_t kMaxPemBytes = 64 * 1024;
constexpr long kValidDays = 825;  // the longest validity browsers accept for a server certificate

template <typename T, void (*Free)(T*)>
struct Deleter {
  void operator()(T* p) const { Free(p); }
};
using Bio = std::unique_ptr<BIO, Deleter<BIO, BIO_free_all>>;
using PKey = std::unique_ptr<EVP_PKEY, Deleter<EVP_PKEY, EVP_PKEY_free>>;
using Cert = std::unique_ptr<X509, Deleter<X509, X509_free>>;

std::string readPem(const std::string& path, const char* what) {
  const FileRead f = readRegularFile(path, kMaxPemBytes);
  if (f.refusal != FileRefusal::None) {
    throw std::runtime_error(std::string("web ") + what + " '" + path + "' " + f.why);
  }
  return *f.bytes;
}

std::string pemOf(const std::function<int(BIO*)>& write) {
  Bio bio(BIO_new(BIO_s_mem()));
  if (!bio || write(bio.get()) != 1) throw std::runtime_error("web certificate: cannot encode PEM");
  char* data = nullptr;
  const long n = BIO_get_mem_data(bio.get(), &data);
  return std::string(data, static_cast<std::size_t>(n));
}

std::string fingerprintOf(X509* cert) {
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int n = 0;
  if (X509_digest(cert, EVP_sha256(), digest, &n) != 1) {
    throw std::runtime_error("web certificate: cannot compute its fingerprint");
  }
  std::string out;
  char hex[4];
  for (unsigned int i = 0; i < n; ++i) {
    std::snprintf(hex, sizeof hex, "%s%02X", i == 0 ? "" : ":", digest[i]);
    out += hex;
  }
  return out;
}

// Writes `text` to a new file `path` readable by its owner only (O_EXCL: a
// file that appeared meanwhile is not overwritten).
void writePrivate(const std::string& path, const std::string& text) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
  if (fd < 0) throw std::runtime_error("cannot create '" + path + "': " + std::strerror(errno));
  const ssize_t n = ::write(fd, text.data(), text.size());
  const bool ok = n == static_cast<ssize_t>(text.size()) && ::fsync(fd) == 0;
  ::close(fd);
  if (!ok) throw std::runtime_error("cannot write '" + path + "'");
}

void addExtension(X509* cert, int nid, const char* value) {
  X509V3_CTX ctx;
  X509V3_set_ctx_nodb(&ctx);
  X509V3_set_ctx(&ctx, cert, cert, nullptr, nullptr, 0);
  X509_EXTENSION* ext = X509V3_EXT_conf_nid(nullptr, &ctx, nid, value);
  if (!ext || X509_add_ext(cert, ext, -1) != 1) {
    X509_EXTENSION_free(ext);
    throw std::runtime_error("web certificate: cannot add an extension");
  }
  X509_EXTENSION_free(ext);
}

WebCertificate make(const std::string& certPath, const std::string& keyPath) {
  PKey key(EVP_EC_gen("P-256"));
  Cert cert(X509_new());
  if (!key || !cert) throw std::runtime_error("web certificate: cannot make a key");
  X509_set_version(cert.get(), 2);  // v3
  unsigned char serial[16];
  if (RAND_bytes(serial, sizeof serial) != 1)
    throw std::runtime_error("web certificate: no randomness");
  serial[0] &= 0x7f;  // a positive serial number
  BIGNUM* bn = BN_bin2bn(serial, sizeof serial, nullptr);
  BN_to_ASN1_INTEGER(bn, X509_get_serialNumber(cert.get()));
  BN_free(bn);
  X509_gmtime_adj(X509_getm_notBefore(cert.get()), -3600);
  X509_gmtime_adj(X509_getm_notAfter(cert.get()), kValidDays * 24 * 3600);
  X509_set_pubkey(cert.get(), key.get());
  X509_NAME* name = X509_get_subject_name(cert.get());
  X509_NAME_add_entry_by_txt(name, "CN", MBSTRING_ASC,
                             reinterpret_cast<const unsigned char*>("microsnap"), -1, -1, 0);
  X509_set_issuer_name(cert.get(), name);
  addExtension(cert.get(), NID_subject_alt_name, "DNS:localhost,DNS:microsnap,IP:127.0.0.1,IP:::1");
  addExtension(cert.get(), NID_basic_constraints, "critical,CA:FALSE");
  addExtension(cert.get(), NID_ext_key_usage, "serverAuth");
  if (X509_sign(cert.get(), key.get(), EVP_sha256()) == 0) {
    throw std::runtime_error("web certificate: cannot sign it");
  }
  WebCertificate out;
  out.keyPem = pemOf([&](BIO* b) {
    return PEM_write_bio_PrivateKey(b, key.get(), nullptr, nullptr, 0, nullptr, nullptr);
  });
  out.certificatePem = pemOf([&](BIO* b) { return PEM_write_bio_X509(b, cert.get()); });
  out.fingerprint = fingerprintOf(cert.get());
  writePrivate(keyPath, out.keyPem);
  writePrivate(certPath, out.certificatePem);
  out.made = true;
  return out;
}

WebCertificate load(const std::string& certPath, const std::string& keyPath) {
  WebCertificate out;
  out.certificatePem = readPem(certPath, "certificate");
  out.keyPem = readPem(keyPath, "key");
  Bio certBio(
      BIO_new_mem_buf(out.certificatePem.data(), static_cast<int>(out.certificatePem.size())));
  Cert cert(PEM_read_bio_X509(certBio.get(), nullptr, nullptr, nullptr));
  if (!cert)
    throw std::runtime_error("web certificate '" + certPath + "' holds no PEM certificate");
  Bio keyBio(BIO_new_mem_buf(out.keyPem.data(), static_cast<int>(out.keyPem.size())));
  PKey key(PEM_read_bio_PrivateKey(keyBio.get(), nullptr, nullptr, nullptr));
  if (!key)
    throw std::runtime_error("web key '" + keyPath + "' holds no unencrypted PEM private key");
  if (X509_check_private_key(cert.get(), key.get()) != 1) {
    throw std::runtime_error("web key '" + keyPath + "' is not the key of '" + certPath + "'");
  }
  if (X509_cmp_current_time(X509_get0_notAfter(cert.get())) <= 0) {
    throw std::runtime_error("web certificate '" + certPath +
                             "' has expired: remove it and its key, and a new pair is made");
  }
  out.fingerprint = fingerprintOf(cert.get());
  return out;
}

}  // namespace

std::string defaultCertificateDir() {
  if (const char* xdg = std::getenv("XDG_CONFIG_HOME"); xdg && *xdg) {
    return std::string(xdg) + "/microsnap/web";
  }
  if (const char* home = std::getenv("HOME"); home && *home) {
    return std::string(home) + "/.config/microsnap/web";
  }
  throw std::runtime_error(
      "no folder for the web certificate: set HOME or name one with --web-cert-dir");
}

WebCertificate loadOrMakeCertificate(const std::string& dir) {
  namespace fs = std::filesystem;
  const std::string certPath = (fs::path(dir) / "cert.pem").string();
  const std::string keyPath = (fs::path(dir) / "key.pem").string();
  std::error_code ec;
  const bool hasCert = fs::exists(fs::symlink_status(certPath, ec));
  const bool hasKey = fs::exists(fs::symlink_status(keyPath, ec));
  WebCertificate out;
  if (hasCert || hasKey) {
    if (!hasCert || !hasKey) {
      throw std::runtime_error(
          "web certificate folder '" + dir + "' holds " +
          (hasCert ? certPath + " but no key.pem" : keyPath + " but no cert.pem") +
          ": remove it, and a new pair is made");
    }
    out = load(certPath, keyPath);
  } else {
    fs::create_directories(dir, ec);
    if (!fs::is_directory(dir)) {
      throw std::runtime_error("web certificate folder '" + dir + "' cannot be made" +
                               (ec ? ": " + ec.message() : ""));
    }
    ::chmod(dir.c_str(), 0700);
    out = make(certPath, keyPath);
  }
  out.certificatePath = certPath;
  out.keyPath = keyPath;
  return out;
}

}  // namespace microsnap::net
