// The web sender's TLS identity (net/web_certificate.h): made once in a
// private folder, read back the same, refused (never overwritten) when the
// folder holds something unusable; and a WebServer over TLS presents it.
#include "net/web_certificate.h"

#include <gtest/gtest.h>
#include <openssl/evp.h>
#include <openssl/ssl.h>
#include <openssl/x509.h>
#include <sys/stat.h>

#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/ssl.hpp>
#include <boost/asio/write.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/ssl.hpp>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <future>
#include <memory>
#include <optional>
#include <regex>
#include <span>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>

#include "net/web_server.h"
#include "test_files.h"

namespace microsnap::net::web_certificate_test {

namespace fs = std::filesystem;
namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace ssl = asio::ssl;
using tcp = asio::ip::tcp;

constexpr auto kTimeout = std::chrono::seconds(5);

std::string fileText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream o;
  o << in.rdbuf();
  return o.str();
}

unsigned modeOf(const fs::path& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return 0;
  return st.st_mode & 07777;
}

// What loadOrMakeCertificate(dir) threw ("" when it did not).
std::string failure(const fs::path& dir) {
  try {
    loadOrMakeCertificate(dir.string());
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

TEST(WebCertificate, FirstCallMakesAPrivatePair) {
  test::TempDir tmp;
  const fs::path dir = tmp.path() / "config" / "web";
  const WebCertificate c = loadOrMakeCertificate(dir.string());
  EXPECT_TRUE(c.made);
  EXPECT_EQ(c.certificatePath, (dir / "cert.pem").string());
  EXPECT_EQ(c.keyPath, (dir / "key.pem").string());
  ASSERT_TRUE(fs::is_regular_file(dir / "cert.pem"));
  ASSERT_TRUE(fs::is_regular_file(dir / "key.pem"));
  EXPECT_EQ(modeOf(dir), 0700u);
  EXPECT_EQ(modeOf(dir / "key.pem"), 0600u);
  EXPECT_EQ(fileText(dir / "cert.pem"), c.certificatePem);
  EXPECT_EQ(fileText(dir / "key.pem"), c.keyPem);
  EXPECT_TRUE(c.certificatePem.starts_with("-----BEGIN CERTIFICATE-----")) << c.certificatePem;
  EXPECT_TRUE(contains(c.keyPem, "PRIVATE KEY-----"));
  EXPECT_TRUE(std::regex_match(c.fingerprint, std::regex("([0-9A-F]{2}:){31}[0-9A-F]{2}")))
      << c.fingerprint;
}

TEST(WebCertificate, SecondCallReadsTheSamePair) {
  test::TempDir tmp;
  const fs::path dir = tmp.path() / "web";
  const WebCertificate first = loadOrMakeCertificate(dir.string());
  const WebCertificate second = loadOrMakeCertificate(dir.string());
  EXPECT_FALSE(second.made);
  EXPECT_EQ(second.fingerprint, first.fingerprint);
  EXPECT_EQ(second.certificatePem, first.certificatePem);
  EXPECT_EQ(second.keyPem, first.keyPem);
}

TEST(WebCertificate, TwoFoldersMakeTwoCertificates) {
  test::TempDir tmp;
  const WebCertificate a = loadOrMakeCertificate((tmp.path() / "a").string());
  const WebCertificate b = loadOrMakeCertificate((tmp.path() / "b").string());
  EXPECT_NE(a.fingerprint, b.fingerprint);
}

TEST(WebCertificate, OneFileWithoutTheOtherIsRefusedAndTheOtherNotMade) {
  test::TempDir tmp;
  for (const std::string present : {"cert.pem", "key.pem"}) {
    const fs::path dir = tmp.path() / ("only-" + present);
    const WebCertificate made = loadOrMakeCertificate(dir.string());
    const std::string absent = present == "cert.pem" ? "key.pem" : "cert.pem";
    fs::remove(dir / absent);
    const std::string kept = fileText(dir / present);
    const std::string why = failure(dir);
    EXPECT_TRUE(contains(why, dir.string())) << why;
    EXPECT_TRUE(contains(why, "no " + absent)) << why;
    EXPECT_FALSE(fs::exists(dir / absent)) << absent << " was made";
    EXPECT_EQ(fileText(dir / present), kept);
  }
}

TEST(WebCertificate, CertificateThatIsNotPemIsNamedAndLeftAlone) {
  test::TempDir tmp;
  const fs::path dir = tmp.path() / "web";
  loadOrMakeCertificate(dir.string());
  const std::string garbage = "this is not a certificate\n";
  fs::remove(dir / "cert.pem");
  test::writeText(dir / "cert.pem", garbage);
  const std::string key = fileText(dir / "key.pem");
  const std::string why = failure(dir);
  EXPECT_TRUE(contains(why, (dir / "cert.pem").string())) << why;
  EXPECT_TRUE(contains(why, "no PEM certificate")) << why;
  EXPECT_EQ(fileText(dir / "cert.pem"), garbage);
  EXPECT_EQ(fileText(dir / "key.pem"), key);
}

TEST(WebCertificate, KeyThatIsNotPemIsNamed) {
  test::TempDir tmp;
  const fs::path dir = tmp.path() / "web";
  loadOrMakeCertificate(dir.string());
  fs::remove(dir / "key.pem");
  test::writeText(dir / "key.pem",
                  "-----BEGIN PRIVATE KEY-----\nnope\n-----END PRIVATE KEY-----\n");
  const std::string why = failure(dir);
  EXPECT_TRUE(contains(why, (dir / "key.pem").string())) << why;
}

TEST(WebCertificate, KeyOfAnotherCertificateIsRefused) {
  test::TempDir tmp;
  const fs::path a = tmp.path() / "a", b = tmp.path() / "b";
  loadOrMakeCertificate(a.string());
  loadOrMakeCertificate(b.string());
  const std::string keyA = fileText(a / "key.pem"), keyB = fileText(b / "key.pem");
  fs::remove(a / "key.pem");
  fs::remove(b / "key.pem");
  test::writeText(a / "key.pem", keyB);
  test::writeText(b / "key.pem", keyA);
  for (const fs::path& dir : {a, b}) {
    const std::string why = failure(dir);
    EXPECT_TRUE(contains(why, "is not the key of")) << why;
    EXPECT_TRUE(contains(why, (dir / "key.pem").string())) << why;
  }
  EXPECT_EQ(fileText(a / "key.pem"), keyB);
}

TEST(WebCertificate, DirectoryInPlaceOfTheCertificateIsRefused) {
  test::TempDir tmp;
  const fs::path dir = tmp.path() / "web";
  loadOrMakeCertificate(dir.string());
  fs::remove(dir / "cert.pem");
  fs::create_directory(dir / "cert.pem");
  const std::string why = failure(dir);
  EXPECT_TRUE(contains(why, (dir / "cert.pem").string())) << why;
  EXPECT_TRUE(fs::is_directory(dir / "cert.pem"));
}

TEST(WebCertificate, FolderThatCannotBeMadeIsNamed) {
  test::TempDir tmp;
  test::writeText(tmp.path() / "file", "a file, not a folder\n");
  const fs::path dir = tmp.path() / "file" / "web";
  const std::string why = failure(dir);
  EXPECT_TRUE(contains(why, dir.string())) << why;
  EXPECT_TRUE(contains(why, "cannot be made")) << why;
}

// --- over TLS ------------------------------------------------------------------------

// SHA-256 of `cert`, as WebCertificate::fingerprint spells it.
std::string fingerprintOf(X509* cert) {
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int n = 0;
  if (X509_digest(cert, EVP_sha256(), digest, &n) != 1) return "";
  std::string out;
  char hex[4];
  for (unsigned int i = 0; i < n; ++i) {
    std::snprintf(hex, sizeof hex, "%s%02X", i == 0 ? "" : ":", digest[i]);
    out += hex;
  }
  return out;
}

// Runs `io` until `done`, at most kTimeout.
bool runUntil(asio::io_context& io, const std::function<bool()>& done) {
  io.restart();
  const auto deadline = std::chrono::steady_clock::now() + kTimeout;
  while (!done()) {
    const auto now = std::chrono::steady_clock::now();
    if (now >= deadline) return false;
    if (io.run_one_for(deadline - now) == 0 && io.stopped()) return done();
  }
  return true;
}

template <typename Start>
beast::error_code await(asio::io_context& io, Start start) {
  auto result = std::make_shared<std::optional<beast::error_code>>();
  start([result](const beast::error_code& ec, auto&&...) { *result = ec; });
  if (!runUntil(io, [&] { return result->has_value(); })) return beast::error::timeout;
  return **result;
}

struct TlsServed {
  TlsServed(const std::string& root, const std::string& certificateDir)
      : server(io, config(root, certificateDir),
               [](std::span<const std::uint8_t>, const PeerAddress&) {}) {
    server.start();
    thread = std::thread([this] { io.run(); });
  }
  ~TlsServed() {
    asio::post(io, [this] { server.stop(); });
    guard.reset();
    io.stop();
    thread.join();
  }
  static WebConfig config(const std::string& root, const std::string& certificateDir) {
    WebConfig c;
    c.bindAddress = "127.0.0.1";
    c.port = 0;
    c.tls = true;
    c.certificateDir = certificateDir;
    c.root = root;
    c.token = "tlstoken";
    return c;
  }
  asio::io_context io;
  asio::executor_work_guard<asio::io_context::executor_type> guard = asio::make_work_guard(io);
  WebServer server;
  std::thread thread;
};

TEST(WebCertificateTls, ServerPresentsTheFolderCertificateOverHttps) {
  test::TempDir tmp;
  const std::string index = "<!doctype html><title>tls</title>\n";
  test::writeText(tmp.path() / "page" / "index.html", index);
  const fs::path certDir = tmp.path() / "cert";
  TlsServed s((tmp.path() / "page").string(), certDir.string());
  EXPECT_TRUE(s.server.certificateMade());
  EXPECT_EQ(s.server.url(), "https://127.0.0.1:" + std::to_string(s.server.port()));
  ASSERT_TRUE(fs::is_regular_file(certDir / "cert.pem"));

  asio::io_context io;
  ssl::context context(ssl::context::tls_client);
  context.set_verify_mode(ssl::verify_none);
  beast::ssl_stream<beast::tcp_stream> stream(io, context);
  ASSERT_FALSE(await(io, [&](auto h) {
    beast::get_lowest_layer(stream).expires_after(kTimeout);
    beast::get_lowest_layer(stream).async_connect(
        tcp::endpoint(asio::ip::make_address("127.0.0.1"), s.server.port()), h);
  }));
  const auto handshake = await(io, [&](auto h) {
    beast::get_lowest_layer(stream).expires_after(kTimeout);
    stream.async_handshake(ssl::stream_base::client, h);
  });
  ASSERT_FALSE(handshake) << handshake.message();

  X509* peer = SSL_get1_peer_certificate(stream.native_handle());
  ASSERT_NE(peer, nullptr);
  const std::string presented = fingerprintOf(peer);
  X509_free(peer);
  EXPECT_EQ(presented, s.server.fingerprint());
  EXPECT_EQ(presented, loadOrMakeCertificate(certDir.string()).fingerprint);

  http::request<http::empty_body> req(http::verb::get, "/", 11);
  req.set(http::field::host, "127.0.0.1");
  ASSERT_FALSE(await(io, [&](auto h) {
    beast::get_lowest_layer(stream).expires_after(kTimeout);
    http::async_write(stream, req, h);
  }));
  beast::flat_buffer buffer;
  http::response<http::string_body> res;
  ASSERT_FALSE(await(io, [&](auto h) {
    beast::get_lowest_layer(stream).expires_after(kTimeout);
    http::async_read(stream, buffer, res, h);
  }));
  EXPECT_EQ(res.result(), http::status::ok);
  EXPECT_EQ(res.body(), index);
}

TEST(WebCertificateTls, SecondServerOnTheSameFolderReusesTheCertificate) {
  test::TempDir tmp;
  test::writeText(tmp.path() / "page" / "index.html", "<!doctype html>\n");
  const std::string certDir = (tmp.path() / "cert").string();
  std::string first;
  {
    TlsServed s((tmp.path() / "page").string(), certDir);
    EXPECT_TRUE(s.server.certificateMade());
    first = s.server.fingerprint();
  }
  TlsServed again((tmp.path() / "page").string(), certDir);
  EXPECT_FALSE(again.server.certificateMade());
  EXPECT_EQ(again.server.fingerprint(), first);
}

TEST(WebCertificateTls, PlainClientOnTheTlsPortIsAFailedHandshake) {
  test::TempDir tmp;
  test::writeText(tmp.path() / "page" / "index.html", "<!doctype html>\n");
  TlsServed s((tmp.path() / "page").string(), (tmp.path() / "cert").string());
  {
    asio::io_context io;
    beast::tcp_stream stream(io);
    ASSERT_FALSE(await(io, [&](auto h) {
      stream.expires_after(kTimeout);
      stream.async_connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), s.server.port()), h);
    }));
    const std::string text = "GET / HTTP/1.1\r\nHost: x\r\n\r\n";
    ASSERT_FALSE(await(io, [&](auto h) {
      stream.expires_after(kTimeout);
      asio::async_write(stream, asio::buffer(text), h);
    }));
    char byte = 0;
    // The server ends the connection (perhaps after a TLS alert): no HTTP answer.
    std::string answer;
    for (int i = 0; i < 4096; ++i) {
      const auto ec = await(io, [&](auto h) {
        stream.expires_after(kTimeout);
        stream.async_read_some(asio::buffer(&byte, 1), h);
      });
      if (ec) break;
      answer += byte;
    }
    EXPECT_FALSE(answer.starts_with("HTTP/")) << answer;
  }
  // The count is the server thread's: read there.
  std::optional<std::uint64_t> failed;
  const auto deadline = std::chrono::steady_clock::now() + kTimeout;
  while (std::chrono::steady_clock::now() < deadline) {
    auto done = std::make_shared<std::promise<std::uint64_t>>();
    auto value = done->get_future();
    asio::post(s.io, [&s, done] { done->set_value(s.server.stats().handshakesFailed); });
    if (value.wait_for(kTimeout) == std::future_status::ready) failed = value.get();
    if (failed && *failed == 1) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  EXPECT_EQ(failed.value_or(0), 1u);
}

}  // namespace microsnap::net::web_certificate_test
