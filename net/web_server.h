// The web sender's server: HTTPS (or plain HTTP on loopback, for tests) with
// Boost.Beast on the receiver's io_context.  It serves the sender page's files
// and takes WebSocket connections at /stream whose binary messages are the
// protocol's datagrams (docs/PROTOCOL.md), one per message: they go into the
// same ReceiverCore as the UDP socket's, so a page is a sender like any other.
// Text goes back to the pages: microsnap's answers to their datagrams and the
// lines the processing writes for them (the route to show).
//
// Everything a client sends is bounded: connections (kMaxWebConnections),
// request headers (8 KiB, no body), the time a request or a TLS handshake may
// take, WebSocket messages (a datagram's size at most), the text waiting to go
// to a slow page.  A WebSocket must present the run's token (?token=) and
// come from this server's own page (its Origin).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "net/address.h"

namespace boost::asio {
class io_context;
}

namespace microsnap::net {

inline constexpr int kMaxWebConnections = 16;  // HTTP and WebSocket together
inline constexpr int kMaxWebSockets = 4;
inline constexpr std::size_t kMaxWebFileBytes = 1 << 20;
inline constexpr std::size_t kMaxWebFiles = 32;
inline constexpr std::size_t kMaxWebQueuedMessages = 64;  // per page: older text is dropped
// A WebSocket message holds one or more whole datagrams, back to back: the
// page sends each frame's fragments as one message (over TCP they arrive
// together anyway; as one message a stalled browser cannot leave a frame
// half-sent past the reassembly timeout).  At most a whole frame's worth.
inline constexpr std::size_t kMaxWebMessageBytes = (4u << 20) + (256u << 10);

struct WebConfig {
  std::string bindAddress;     // empty: every address (IPv6 and IPv4); plain HTTP: 127.0.0.1
  std::uint16_t port = 8443;   // 0: any free port
  bool tls = true;             // false: plain HTTP, refused on any but a loopback address
  std::string certificateDir;  // TLS: where cert.pem and key.pem are kept (made if absent)
  std::string root;            // the page's files (a flat folder: index.html, ...)
  std::string token;           // what a WebSocket must present; empty: made at random
};

struct WebStats {
  std::uint64_t connections = 0;         // accepted
  std::uint64_t connectionsRefused = 0;  // beyond kMaxWebConnections
  std::uint64_t handshakesFailed = 0;    // TLS
  std::uint64_t requests = 0, notFound = 0, badRequests = 0;
  std::uint64_t upgradesRefused = 0;  // wrong token or origin, or too many pages
  std::uint64_t websockets = 0;       // opened, ever
  int websocketsOpen = 0;
  std::uint64_t messages = 0, messageBytes = 0;
  std::uint64_t messagesRefused = 0;  // text, or beyond a datagram's size (the page is closed)
  std::uint64_t textSent = 0, textDropped = 0;
  std::string lastRefusal;  // what was refused last, and from where
  [[nodiscard]] std::string json() const;
};

class WebServer {
 public:
  // A datagram from the page at `from`; called on the io_context's thread.
  using DatagramSink = std::function<void(std::span<const std::uint8_t>, const PeerAddress& from)>;
  WebServer(boost::asio::io_context& io, WebConfig config, DatagramSink sink);
  ~WebServer();
  WebServer(const WebServer&) = delete;
  WebServer& operator=(const WebServer&) = delete;

  // Reads the page's files and (TLS) the certificate, binds and listens.
  // Throws std::runtime_error naming what is wrong: the address, the port,
  // the folder, a file, the certificate.  Call before the io_context runs.
  void start();
  // Closes the listener and every connection.  On the io_context's thread.
  void stop();
  // On the io_context's thread: `datagram` to the page at `to`; false when no
  // page is connected from there.
  bool answer(const std::vector<std::uint8_t>& datagram, const PeerAddress& to);
  // On the io_context's thread: `text` to every page connected.
  void broadcast(const std::string& text);
  // Whether `peer` is the address of one of the last 16 pages that
  // connected, still or no longer (on the io_context's thread).
  [[nodiscard]] bool isPage(const PeerAddress& peer) const;

  [[nodiscard]] WebStats stats() const;  // on the io_context's thread
  [[nodiscard]] std::uint16_t port() const;
  [[nodiscard]] const std::string& token() const;
  [[nodiscard]] const std::string& fingerprint() const;  // TLS: the certificate's SHA-256
  [[nodiscard]] bool certificateMade() const;
  // "https://[::]:8443" or "http://127.0.0.1:8080".
  [[nodiscard]] std::string url() const;

 private:
  std::shared_ptr<struct WebServerState> impl_;
};

// A WebSocket message's datagrams, each as long as its header says; what
// remains when a header says more than is left (or than a datagram may be)
// is one piece more, for the decoder to refuse.
std::vector<std::span<const std::uint8_t>> splitDatagrams(std::span<const std::uint8_t> message);

// The addresses of this machine's network interfaces a phone could reach
// (IPv4 and global IPv6; not loopback), as text.
std::vector<std::string> interfaceAddresses();

}  // namespace microsnap::net
