#include "net/web_server.h"

#include <ifaddrs.h>
#include <net/if.h>
#include <openssl/crypto.h>
#include <openssl/rand.h>

#include <algorithm>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/ip/v6_only.hpp>
#include <boost/asio/ssl.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/ssl.hpp>
#include <boost/beast/websocket.hpp>
#include <boost/beast/websocket/ssl.hpp>
#include <deque>
#include <filesystem>
#include <map>
#include <optional>
#include <stdexcept>

#include "net/file_read.h"
#include "net/protocol.h"
#include "net/web_certificate.h"

namespace microsnap::net {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace ssl = asio::ssl;
using tcp = asio::ip::tcp;

namespace {

constexpr auto kRequestTimeout = std::chrono::seconds(30);
constexpr auto kHandshakeTimeout = std::chrono::seconds(10);
constexpr std::size_t kMaxHeaderBytes = 8 * 1024;
constexpr std::size_t kTokenChars = 12;

struct File {
  std::string type, body;
};

const char* contentType(const std::string& name) {
  const std::string ext = std::filesystem::path(name).extension().string();
  if (ext == ".html") return "text/html; charset=utf-8";
  if (ext == ".js") return "text/javascript; charset=utf-8";
  if (ext == ".css") return "text/css; charset=utf-8";
  if (ext == ".svg") return "image/svg+xml";
  if (ext == ".png") return "image/png";
  if (ext == ".ico") return "image/x-icon";
  if (ext == ".json") return "application/json";
  return nullptr;
}

bool plainName(const std::string& name) {
  if (name.empty() || name.size() > 64 || name[0] == '.') return false;
  for (const char c : name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '.' || c == '-' || c == '_';
    if (!ok) return false;
  }
  return true;
}

// The page's files, read once at the start: requests never touch the disk.
std::map<std::string, File> readFiles(const std::string& root) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(root, ec)) {
    throw std::runtime_error("web page folder '" + root + "' is not a folder");
  }
  std::map<std::string, File> files;
  for (const auto& e : fs::directory_iterator(root, ec)) {
    const std::string name = e.path().filename().string();
    const char* type = contentType(name);
    if (!type || !plainName(name) || !e.is_regular_file()) continue;
    if (files.size() == kMaxWebFiles) {
      throw std::runtime_error("web page folder '" + root + "' holds more than " +
                               std::to_string(kMaxWebFiles) + " files to serve");
    }
    const FileRead f = readRegularFile(e.path().string(), kMaxWebFileBytes);
    if (f.refusal != FileRefusal::None) {
      throw std::runtime_error("web page file '" + e.path().string() + "' " + f.why);
    }
    files[name] = File{type, *f.bytes};
  }
  if (ec) throw std::runtime_error("web page folder '" + root + "': " + ec.message());
  if (!files.contains("index.html")) {
    throw std::runtime_error("web page folder '" + root + "' has no index.html");
  }
  return files;
}

std::string randomToken() {
  static constexpr char kAlphabet[] = "abcdefghjkmnpqrstuvwxyz23456789";  // no 0/o, 1/l/i
  unsigned char bytes[kTokenChars];
  if (RAND_bytes(bytes, sizeof bytes) != 1)
    throw std::runtime_error("web: no randomness for a token");
  std::string token;
  for (const unsigned char b : bytes) token += kAlphabet[b % (sizeof kAlphabet - 1)];
  return token;
}

// The value of `key` in a request target's query ("/stream?token=abc").
std::string queryValue(std::string_view target, std::string_view key) {
  const auto q = target.find('?');
  if (q == std::string_view::npos) return {};
  std::string_view rest = target.substr(q + 1);
  while (!rest.empty()) {
    const auto amp = rest.find('&');
    const std::string_view pair = rest.substr(0, amp);
    if (pair.size() > key.size() && pair.substr(0, key.size()) == key && pair[key.size()] == '=') {
      return std::string(pair.substr(key.size() + 1));
    }
    if (amp == std::string_view::npos) break;
    rest = rest.substr(amp + 1);
  }
  return {};
}

std::string_view pathOf(std::string_view target) {
  return target.substr(0, target.find('?'));
}

bool sameSecret(const std::string& a, const std::string& b) {
  return a.size() == b.size() && CRYPTO_memcmp(a.data(), b.data(), a.size()) == 0;
}

}  // namespace

std::vector<std::span<const std::uint8_t>> splitDatagrams(std::span<const std::uint8_t> message) {
  std::vector<std::span<const std::uint8_t>> out;
  while (!message.empty()) {
    std::size_t n = message.size();  // what cannot be split goes whole, for the decoder to refuse
    if (message.size() >= kHeaderBytes) {
      const std::size_t payload = message[24] | (std::size_t{message[25]} << 8);
      const std::size_t size =
          kHeaderBytes + payload + ((message[6] & kFlagAuthenticated) ? kTagBytes : 0);
      if (size <= kMaxDatagramBytes && size <= message.size()) n = size;
    }
    out.push_back(message.first(n));
    message = message.subspan(n);
  }
  return out;
}

namespace {

bool isLoopback(const asio::ip::address& a) {
  return a.is_loopback() ||
         (a.is_v6() && a.to_v6().is_v4_mapped() &&
          asio::ip::make_address_v4(asio::ip::v4_mapped, a.to_v6()).is_loopback());
}

}  // namespace

// What the server and its connections share; connections hold it, so it
// outlives any handler still queued when the server goes.
struct WebServerState {
  WebServerState(asio::io_context& i, WebConfig c, WebServer::DatagramSink s)
      : io(i),
        config(std::move(c)),
        sink(std::move(s)),
        acceptor(i),
        retry(i),
        tlsContext(ssl::context::tls_server) {}

  struct Page {  // a connected WebSocket: where to send its text and answers
    PeerAddress peer;
    std::function<void(std::string, bool binary)> send;
    std::function<void()> close;
  };

  asio::io_context& io;
  WebConfig config;
  WebServer::DatagramSink sink;
  tcp::acceptor acceptor;
  asio::steady_timer retry;  // a failed accept is tried again after a pause
  ssl::context tlsContext;
  std::map<std::string, File> files;
  std::string fingerprint;
  bool certificateMade = false;
  std::uint16_t boundPort = 0;
  std::string bound;
  bool stopped = false;
  int open = 0;  // connections, HTTP and WebSocket
  std::map<std::uint64_t, Page> pages;
  std::deque<PeerAddress> recentPages;  // the last pages' addresses, connected or gone
  std::map<std::uint64_t, std::function<void()>> httpClosers;
  std::uint64_t nextId = 0;
  WebStats stats;

  void refuse(const std::string& what, const std::string& from) {
    stats.lastRefusal = what + " (from " + from + ")";
  }

  void accept(const std::shared_ptr<WebServerState>& self);
};

namespace {

// One connection's requests, then (at /stream) its WebSocket.
template <typename Stream>
class HttpSession : public std::enable_shared_from_this<HttpSession<Stream>> {
 public:
  HttpSession(Stream stream, std::shared_ptr<WebServerState> server, std::string from)
      : stream_(std::move(stream)), server_(std::move(server)), from_(std::move(from)) {}

  void run() {
    id_ = server_->nextId++;
    server_->httpClosers[id_] = [weak = this->weak_from_this()] {
      if (auto s = weak.lock()) s->closeSocket();
    };
    if constexpr (std::is_same_v<Stream, beast::ssl_stream<beast::tcp_stream>>) {
      beast::get_lowest_layer(stream_).expires_after(kHandshakeTimeout);
      stream_.async_handshake(
          ssl::stream_base::server, [self = this->shared_from_this()](const beast::error_code& ec) {
            if (ec) {
              ++self->server_->stats.handshakesFailed;
              self->server_->refuse("TLS handshake: " + ec.message(), self->from_);
              return self->done();
            }
            self->read();
          });
    } else {
      read();
    }
  }

  ~HttpSession() {
    if (!upgraded_) done();
  }

 private:
  void closeSocket() {
    beast::error_code ignored;
    beast::get_lowest_layer(stream_).socket().close(ignored);
  }

  void done() {
    if (finished_) return;
    finished_ = true;
    server_->httpClosers.erase(id_);
    if (!upgraded_) --server_->open;
  }

  void read() {
    parser_.emplace();
    parser_->header_limit(kMaxHeaderBytes);
    parser_->body_limit(0);
    beast::get_lowest_layer(stream_).expires_after(kRequestTimeout);
    http::async_read(stream_, buffer_, *parser_,
                     [self = this->shared_from_this()](const beast::error_code& ec, std::size_t) {
                       self->onRead(ec);
                     });
  }

  void onRead(const beast::error_code& ec) {
    if (ec == http::error::end_of_stream || ec == asio::error::operation_aborted ||
        ec == beast::error::timeout || ec == asio::error::eof ||
        ec == ssl::error::stream_truncated) {
      return shutdown();
    }
    if (ec) {
      ++server_->stats.badRequests;
      server_->refuse("HTTP request: " + ec.message(), from_);
      return respond(http::status::bad_request, "bad request: " + ec.message() + "\n", false);
    }
    ++server_->stats.requests;
    http::request<http::empty_body> req = parser_->release();
    const std::string_view target(req.target().data(), req.target().size());
    if (websocket::is_upgrade(req)) return upgrade(std::move(req));
    if (req.method() != http::verb::get && req.method() != http::verb::head) {
      ++server_->stats.badRequests;
      return respond(http::status::method_not_allowed, "only GET\n", req.keep_alive());
    }
    std::string name(pathOf(target));
    name = name == "/" ? std::string("index.html") : name.substr(1);
    const auto file = server_->files.find(name);
    if (file == server_->files.end()) {
      ++server_->stats.notFound;
      return respond(http::status::not_found, "not found\n", req.keep_alive());
    }
    auto res = std::make_shared<http::response<http::string_body>>(http::status::ok, req.version());
    headers(*res, file->second.type);
    res->body() = req.method() == http::verb::head ? std::string() : file->second.body;
    res->prepare_payload();
    if (req.method() == http::verb::head) res->content_length(file->second.body.size());
    res->keep_alive(req.keep_alive());
    write(res);
  }

  static void headers(http::response<http::string_body>& res, const std::string& type) {
    res.set(http::field::server, "microsnap");
    res.set(http::field::content_type, type);
    res.set(http::field::cache_control, "no-store");
    res.set("X-Content-Type-Options", "nosniff");
    res.set("Referrer-Policy", "no-referrer");
    res.set("Content-Security-Policy",
            "default-src 'self'; connect-src 'self'; img-src 'self' blob: data:; "
            "media-src 'self' blob: mediastream:; frame-ancestors 'none'");
  }

  void respond(http::status status, std::string body, bool keepAlive) {
    auto res = std::make_shared<http::response<http::string_body>>(status, 11);
    headers(*res, "text/plain; charset=utf-8");
    res->body() = std::move(body);
    res->prepare_payload();
    res->keep_alive(keepAlive);
    write(res);
  }

  void write(const std::shared_ptr<http::response<http::string_body>>& res) {
    http::async_write(
        stream_, *res,
        [self = this->shared_from_this(), res](const beast::error_code& ec, std::size_t) {
          if (ec || !res->keep_alive()) return self->shutdown();
          self->read();
        });
  }

  void shutdown() {
    beast::error_code ignored;
    beast::get_lowest_layer(stream_).socket().shutdown(tcp::socket::shutdown_both, ignored);
    done();
  }

  void upgrade(http::request<http::empty_body> req);

  Stream stream_;
  std::shared_ptr<WebServerState> server_;
  std::string from_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::empty_body>> parser_;
  std::uint64_t id_ = 0;
  bool upgraded_ = false, finished_ = false;
};

// A page streaming: each binary message a datagram into the sink; text and
// answers back, one write at a time, the oldest text dropped when too much waits.
template <typename Stream>
class PageSession : public std::enable_shared_from_this<PageSession<Stream>> {
 public:
  PageSession(Stream stream, std::shared_ptr<WebServerState> server, PeerAddress peer)
      : ws_(std::move(stream)), server_(std::move(server)), peer_(peer) {}

  ~PageSession() {
    server_->pages.erase(id_);
    server_->httpClosers.erase(id_);
    --server_->stats.websocketsOpen;
    --server_->open;
  }

  void run(http::request<http::empty_body> req) {
    id_ = server_->nextId++;
    ++server_->stats.websockets;
    ++server_->stats.websocketsOpen;
    beast::get_lowest_layer(ws_).expires_never();
    ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
    ws_.set_option(websocket::stream_base::decorator(
        [](websocket::response_type& res) { res.set(http::field::server, "microsnap"); }));
    ws_.read_message_max(kMaxWebMessageBytes);
    server_->recentPages.push_back(peer_);
    if (server_->recentPages.size() > 16) server_->recentPages.pop_front();
    // A stopping server closes the connection while it is being accepted, too.
    server_->httpClosers[id_] = [weak = this->weak_from_this()] {
      if (auto s = weak.lock()) s->closeSocket();
    };
    ws_.async_accept(req, [self = this->shared_from_this()](const beast::error_code& ec) {
      self->server_->httpClosers.erase(self->id_);
      if (ec) {
        self->server_->refuse("WebSocket accept: " + ec.message(), self->peer_.endpointText());
        return;
      }
      // Only now a page: text written before the handshake's answer has gone
      // would go out in the client's (masked) form, which pages refuse.
      self->server_->pages[self->id_] =
          WebServerState::Page{self->peer_,
                               [weak = self->weak_from_this()](std::string m, bool binary) {
                                 if (auto s = weak.lock()) s->send(std::move(m), binary);
                               },
                               [weak = self->weak_from_this()] {
                                 if (auto s = weak.lock()) s->closeSocket();
                               }};
      self->read();
    });
  }

  void send(std::string message, bool binary) {
    if (queue_.size() >= kMaxWebQueuedMessages) {
      // A page that does not keep up loses its oldest text (a route line
      // superseded by the newer ones), never an answer.
      const auto text = std::find_if(queue_.begin() + (writing_ ? 1 : 0), queue_.end(),
                                     [](const auto& m) { return !m.second; });
      ++server_->stats.textDropped;  // counts an answer dropped too, when only answers wait
      if (text == queue_.end()) return;
      queue_.erase(text);
    }
    queue_.emplace_back(std::move(message), binary);
    if (!writing_) writeNext();
  }

  void closeSocket() {
    beast::error_code ignored;
    beast::get_lowest_layer(ws_).socket().close(ignored);
  }

 private:
  void read() {
    ws_.async_read(buffer_,
                   [self = this->shared_from_this()](const beast::error_code& ec, std::size_t n) {
                     self->onRead(ec, n);
                   });
  }

  void onRead(const beast::error_code& ec, std::size_t n) {
    if (ec == websocket::error::message_too_big || ec == websocket::error::buffer_overflow) {
      ++server_->stats.messagesRefused;
      server_->refuse("a WebSocket message beyond " + std::to_string(kMaxWebMessageBytes) +
                          " bytes (the page was closed)",
                      peer_.endpointText());
      return;  // Beast closes the stream with "message too big"
    }
    if (ec == websocket::error::closed || ec == asio::error::eof ||
        ec == asio::error::operation_aborted || ec == beast::error::timeout ||
        ec == asio::error::connection_reset) {
      return;  // the page went
    }
    if (ec) {  // a broken frame, text that is not UTF-8, ...: Beast closes the page
      ++server_->stats.messagesRefused;
      server_->refuse("WebSocket: " + ec.message() + " (the page was closed)",
                      peer_.endpointText());
      return;
    }
    ++server_->stats.messages;
    server_->stats.messageBytes += n;
    if (!ws_.got_binary()) {
      ++server_->stats.messagesRefused;
      server_->refuse("a text WebSocket message (datagrams are binary)", peer_.endpointText());
    } else {
      const auto data = buffer_.cdata();
      for (const auto datagram : splitDatagrams(std::span<const std::uint8_t>(
               static_cast<const std::uint8_t*>(data.data()), data.size()))) {
        server_->sink(datagram, peer_);
      }
    }
    buffer_.consume(buffer_.size());
    read();
  }

  void writeNext() {
    if (queue_.empty()) {
      writing_ = false;
      return;
    }
    writing_ = true;
    ws_.binary(queue_.front().second);
    ws_.async_write(asio::buffer(queue_.front().first),
                    [self = this->shared_from_this()](const beast::error_code& ec, std::size_t) {
                      if (ec) return;
                      if (!self->queue_.front().second) ++self->server_->stats.textSent;
                      self->queue_.pop_front();
                      self->writeNext();
                    });
  }

  websocket::stream<Stream> ws_;
  std::shared_ptr<WebServerState> server_;
  PeerAddress peer_;
  std::uint64_t id_ = 0;
  beast::flat_buffer buffer_;
  std::deque<std::pair<std::string, bool>> queue_;
  bool writing_ = false;
};

template <typename Stream>
void HttpSession<Stream>::upgrade(http::request<http::empty_body> req) {
  const std::string_view target(req.target().data(), req.target().size());
  const std::string scheme = server_->config.tls ? "https://" : "http://";
  const std::string origin(req[http::field::origin]);
  const std::string host(req[http::field::host]);
  std::string why;
  if (pathOf(target) != "/stream") {
    why = "a WebSocket at '" + std::string(pathOf(target).substr(0, 64)) + "' (only /stream)";
  } else if (!sameSecret(queryValue(target, "token"), server_->config.token)) {
    why = "a WebSocket without the run's token";
  } else if (origin != scheme + host) {
    why = "a WebSocket from another page's origin '" + origin.substr(0, 100) + "'";
  } else if (server_->stats.websocketsOpen >= kMaxWebSockets) {
    why = "a WebSocket beyond " + std::to_string(kMaxWebSockets) + " pages";
  }
  if (!why.empty()) {
    ++server_->stats.upgradesRefused;
    server_->refuse(why, from_);
    return respond(http::status::forbidden, why + "\n", false);
  }
  beast::error_code ec;
  const auto remote = beast::get_lowest_layer(stream_).socket().remote_endpoint(ec);
  const auto peer = ec ? std::nullopt : peerOf(remote.data());
  if (!peer) return shutdown();
  upgraded_ = true;
  done();  // the connection is the page's now: still counted open, by the page
  std::make_shared<PageSession<Stream>>(std::move(stream_), server_, *peer)->run(std::move(req));
}

}  // namespace

void WebServerState::accept(const std::shared_ptr<WebServerState>& self) {
  acceptor.async_accept([self](const beast::error_code& ec, tcp::socket socket) {
    if (ec == asio::error::operation_aborted || self->stopped) return;
    if (ec) {  // out of file descriptors, ...: try again in a while, not at once
      self->refuse("accepting a connection: " + ec.message(), "the listener");
      self->retry.expires_after(std::chrono::milliseconds(100));
      self->retry.async_wait([self](const beast::error_code& e) {
        if (!e && !self->stopped) self->accept(self);
      });
      return;
    }
    beast::error_code ignored;
    const auto remote = socket.remote_endpoint(ignored);
    const auto peer = peerOf(remote.data());
    const std::string from = peer ? peer->endpointText() : std::string("?");
    if (self->open >= kMaxWebConnections) {
      ++self->stats.connectionsRefused;
      self->refuse("a connection beyond " + std::to_string(kMaxWebConnections), from);
      socket.close(ignored);
    } else {
      ++self->open;
      ++self->stats.connections;
      beast::tcp_stream tcpStream(std::move(socket));
      if (self->config.tls) {
        std::make_shared<HttpSession<beast::ssl_stream<beast::tcp_stream>>>(
            beast::ssl_stream<beast::tcp_stream>(std::move(tcpStream), self->tlsContext), self,
            from)
            ->run();
      } else {
        std::make_shared<HttpSession<beast::tcp_stream>>(std::move(tcpStream), self, from)->run();
      }
    }
    self->accept(self);
  });
}

WebServer::WebServer(asio::io_context& io, WebConfig config, DatagramSink sink)
    : impl_(std::make_shared<WebServerState>(io, std::move(config), std::move(sink))) {}

WebServer::~WebServer() = default;

void WebServer::start() {
  WebServerState& m = *impl_;
  m.files = readFiles(m.config.root);
  if (m.config.token.empty()) m.config.token = randomToken();
  boost::system::error_code ec;
  asio::ip::address address;
  if (m.config.bindAddress.empty()) {
    address = m.config.tls ? asio::ip::address(asio::ip::address_v6::any())
                           : asio::ip::address(asio::ip::address_v4::loopback());
  } else {
    address = asio::ip::make_address(m.config.bindAddress, ec);
    if (ec)
      throw std::runtime_error("--web-bind: '" + m.config.bindAddress + "' is not an IP address");
  }
  if (!m.config.tls && !isLoopback(address)) {
    throw std::runtime_error(
        "--web-http serves the page without TLS, which only this machine may reach: bind it to "
        "127.0.0.1 or ::1, not " +
        address.to_string());
  }
  if (m.config.tls) {
    const WebCertificate c = loadOrMakeCertificate(
        m.config.certificateDir.empty() ? defaultCertificateDir() : m.config.certificateDir);
    m.tlsContext.set_options(ssl::context::default_workarounds | ssl::context::no_sslv2 |
                             ssl::context::no_sslv3 | ssl::context::no_tlsv1 |
                             ssl::context::no_tlsv1_1);
    m.tlsContext.use_certificate_chain(asio::buffer(c.certificatePem), ec);
    if (!ec) m.tlsContext.use_private_key(asio::buffer(c.keyPem), ssl::context::pem, ec);
    if (ec)
      throw std::runtime_error("web certificate '" + c.certificatePath + "': " + ec.message());
    m.fingerprint = c.fingerprint;
    m.certificateMade = c.made;
  }
  auto listen = [&](const asio::ip::address& a) {
    const tcp::endpoint endpoint(a, m.config.port);
    m.acceptor.open(endpoint.protocol(), ec);
    if (!ec && a.is_v6() && a.is_unspecified()) m.acceptor.set_option(asio::ip::v6_only(false), ec);
    if (!ec) m.acceptor.set_option(tcp::acceptor::reuse_address(true), ec);
    if (!ec) m.acceptor.bind(endpoint, ec);
    if (!ec) m.acceptor.listen(asio::socket_base::max_listen_connections, ec);
    if (ec && m.acceptor.is_open()) {
      boost::system::error_code ignored;
      m.acceptor.close(ignored);
    }
  };
  listen(address);
  if (ec && m.config.bindAddress.empty() && m.config.tls) listen(asio::ip::address_v4::any());
  if (ec) {
    throw std::runtime_error("cannot serve the web page on " + address.to_string() + " port " +
                             std::to_string(m.config.port) + ": " + ec.message());
  }
  const auto local = m.acceptor.local_endpoint();
  m.boundPort = local.port();
  const auto a = local.address();
  m.bound = a.is_v6() ? "[" + a.to_string() + "]:" + std::to_string(m.boundPort)
                      : a.to_string() + ":" + std::to_string(m.boundPort);
  m.accept(impl_);
}

void WebServer::stop() {
  WebServerState& m = *impl_;
  if (m.stopped) return;
  m.stopped = true;
  boost::system::error_code ignored;
  m.acceptor.close(ignored);
  m.retry.cancel();
  const auto pages = m.pages;
  for (const auto& [id, page] : pages) page.close();
  const auto closers = m.httpClosers;
  for (const auto& [id, close] : closers) close();
}

bool WebServer::answer(const std::vector<std::uint8_t>& datagram, const PeerAddress& to) {
  for (auto& [id, page] : impl_->pages) {
    if (page.peer == to) {
      page.send(std::string(datagram.begin(), datagram.end()), true);
      return true;
    }
  }
  return false;
}

void WebServer::broadcast(const std::string& text) {
  for (auto& [id, page] : impl_->pages) page.send(text, false);
}

bool WebServer::isPage(const PeerAddress& peer) const {
  const auto& recent = impl_->recentPages;
  return std::find(recent.begin(), recent.end(), peer) != recent.end();
}

WebStats WebServer::stats() const {
  return impl_->stats;
}

std::uint16_t WebServer::port() const {
  return impl_->boundPort;
}

const std::string& WebServer::token() const {
  return impl_->config.token;
}

const std::string& WebServer::fingerprint() const {
  return impl_->fingerprint;
}

bool WebServer::certificateMade() const {
  return impl_->certificateMade;
}

std::string WebServer::url() const {
  return (impl_->config.tls ? "https://" : "http://") + impl_->bound;
}

std::vector<std::string> interfaceAddresses() {
  std::vector<std::string> out;
  ifaddrs* list = nullptr;
  if (getifaddrs(&list) != 0) return out;
  for (const ifaddrs* i = list; i; i = i->ifa_next) {
    if (!i->ifa_addr || (i->ifa_flags & IFF_LOOPBACK) || !(i->ifa_flags & IFF_UP)) continue;
    const auto peer = peerOf(i->ifa_addr);
    if (!peer) continue;
    if (!peer->isV4() && (peer->ip[0] & 0xe0) != 0x20) continue;  // global unicast IPv6 only
    const std::string text = peer->addressText();
    if (std::find(out.begin(), out.end(), text) == out.end()) out.push_back(text);
  }
  freeifaddrs(list);
  return out;
}

}  // namespace microsnap::net
