// The web sender's server (net/web_server.h) through a Boost.Beast client on
// loopback, plain HTTP: the page's files and nothing else, bounded requests,
// the WebSocket's token and origin, datagrams into the sink (and, through a
// Receiver, into the queue), text and answers back to the page, the
// connection limit.  Every wait is bounded (kTimeout); nothing asserts on timing.
#include "net/web_server.h"

#include <gtest/gtest.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <boost/asio/connect.hpp>
#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/ip/udp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/write.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <filesystem>
#include <functional>
#include <future>
#include <initializer_list>
#include <memory>
#include <optional>
#include <random>
#include <span>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "net/handoff_queue.h"
#include "net/protocol.h"
#include "net/receiver.h"
#include "test_files.h"
#include "test_streams.h"

namespace microsnap::net::web_server_test {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace fs = std::filesystem;
using tcp = asio::ip::tcp;
using Bytes = std::vector<std::uint8_t>;

constexpr auto kTimeout = std::chrono::seconds(5);  // no wait lasts longer
const std::string kToken = "fixedtoken42";
const std::string kIndex =
    "<!doctype html><title>page</title><script src=\"sender.js\"></script>\n";
const std::string kScript = "console.log('sender');\n";

// Polls `done` until it holds or kTimeout has passed.
bool waitFor(const std::function<bool()>& done) {
  const auto deadline = std::chrono::steady_clock::now() + kTimeout;
  while (!done()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return true;
}

// A page folder: index.html, sender.js, and files that must not be served.
struct PageFolder {
  PageFolder() {
    test::writeText(dir.path() / "index.html", kIndex);
    test::writeText(dir.path() / "sender.js", kScript);
    test::writeText(dir.path() / "notes.txt", "not a page file\n");
    test::writeText(dir.path() / ".hidden.js", "hidden\n");
    test::writeText(dir.path() / "sub" / "inner.js", "inner\n");
  }
  [[nodiscard]] std::string root() const { return dir.path().string(); }
  test::TempDir dir;
};

WebConfig plainConfig(const std::string& root) {
  WebConfig c;
  c.bindAddress = "127.0.0.1";
  c.port = 0;
  c.tls = false;
  c.root = root;
  c.token = kToken;
  return c;
}

// A WebServer on its own io_context thread; what its sink got, kept on that thread.
struct Served {
  struct Datagram {
    Bytes bytes;
    PeerAddress from;
  };
  // Runs `f` on the server's thread and returns what it returned.
  template <typename F>
  auto onServer(F f) {
    using R = decltype(f());
    auto task = std::make_shared<std::packaged_task<R()>>(std::move(f));
    auto result = task->get_future();
    asio::post(io, [task] { (*task)(); });
    if (result.wait_for(kTimeout) != std::future_status::ready) {
      throw std::runtime_error("the server's thread did not answer");
    }
    return result.get();
  }
  explicit Served(const std::string& root)
      : server(io, plainConfig(root),
               [this](std::span<const std::uint8_t> d, const PeerAddress& from) {
                 got.push_back({Bytes(d.begin(), d.end()), from});
               }) {
    server.start();
    thread = std::thread([this] { io.run(); });
  }
  ~Served() {
    try {
      onServer([this] { server.stop(); });
    } catch (const std::exception&) {
    }
    guard.reset();
    io.stop();
    thread.join();
  }
  Served(const Served&) = delete;
  Served& operator=(const Served&) = delete;

  WebStats stats() {
    return onServer([this] { return server.stats(); });
  }
  std::vector<Datagram> received() {
    return onServer([this] { return got; });
  }

  asio::io_context io;
  asio::executor_work_guard<asio::io_context::executor_type> guard = asio::make_work_guard(io);
  std::vector<Datagram> got;  // on the server's thread
  WebServer server;
  std::thread thread;
};

// Runs the client's `io` until `done`, at most kTimeout.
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

// Starts an asynchronous operation with `start(handler)` and waits for it
// (at most kTimeout: then beast::error::timeout).  The handler owns its
// result, so an operation still pending after a timeout writes nowhere stale.
template <typename Start>
beast::error_code await(asio::io_context& io, Start start) {
  auto result = std::make_shared<std::optional<beast::error_code>>();
  start([result](const beast::error_code& ec, auto&&...) { *result = ec; });
  if (!runUntil(io, [&] { return result->has_value(); })) return beast::error::timeout;
  return **result;
}

tcp::endpoint loopback(std::uint16_t port) {
  return {asio::ip::make_address("127.0.0.1"), port};
}

std::string hostOf(std::uint16_t port) {
  return "127.0.0.1:" + std::to_string(port);
}

// One HTTP connection.
struct HttpClient {
  explicit HttpClient(std::uint16_t port) : port_(port) {
    const auto ec = await(io, [&](auto h) {
      stream.expires_after(kTimeout);
      stream.async_connect(loopback(port_), h);
    });
    if (ec) throw std::runtime_error("cannot connect: " + ec.message());
  }
  beast::error_code sendRaw(const std::string& text) {
    return await(io, [&](auto h) {
      stream.expires_after(kTimeout);
      asio::async_write(stream, asio::buffer(text), h);
    });
  }
  template <typename Parser>
  beast::error_code read(Parser& parser) {
    return await(io, [&](auto h) {
      stream.expires_after(kTimeout);
      http::async_read(stream, buffer, parser, h);
    });
  }
  // `method target`, and its response (nullopt: refused or closed).
  std::optional<http::response<http::string_body>> request(http::verb method,
                                                           const std::string& target) {
    http::request<http::empty_body> req(method, target, 11);
    req.set(http::field::host, hostOf(port_));
    req.keep_alive(true);
    const auto written = await(io, [&](auto h) {
      stream.expires_after(kTimeout);
      http::async_write(stream, req, h);
    });
    if (written) return std::nullopt;
    http::response_parser<http::string_body> parser;
    parser.skip(method == http::verb::head);  // a HEAD response has no body to read
    if (read(parser)) return std::nullopt;
    return parser.release();
  }
  std::optional<http::response<http::string_body>> get(const std::string& target) {
    return request(http::verb::get, target);
  }

  asio::io_context io;
  beast::tcp_stream stream{io};
  beast::flat_buffer buffer;

 private:
  std::uint16_t port_;
};

// One page's WebSocket.
struct PageClient {
  explicit PageClient(std::uint16_t port) : port_(port) {}
  // Connects and asks for `target` from `origin` (none: no Origin header);
  // the server's answer to the upgrade is in `response`.
  beast::error_code open(const std::string& target, const std::optional<std::string>& origin) {
    auto ec = await(io, [&](auto h) {
      beast::get_lowest_layer(ws).expires_after(kTimeout);
      beast::get_lowest_layer(ws).async_connect(loopback(port_), h);
    });
    if (ec) return ec;
    if (origin) {
      ws.set_option(websocket::stream_base::decorator(
          [o = *origin](websocket::request_type& req) { req.set(http::field::origin, o); }));
    }
    return await(io, [&](auto h) {
      beast::get_lowest_layer(ws).expires_after(kTimeout);
      ws.async_handshake(response, hostOf(port_), target, h);
    });
  }
  // The page as the server's own page opens it: the token, the server's origin.
  beast::error_code open() { return open("/stream?token=" + kToken, "http://" + hostOf(port_)); }

  beast::error_code send(const Bytes& message, bool binary = true) {
    ws.binary(binary);
    return await(io, [&](auto h) {
      beast::get_lowest_layer(ws).expires_after(kTimeout);
      ws.async_write(asio::buffer(message), h);
    });
  }
  beast::error_code sendText(const std::string& text) {
    return send(Bytes(text.begin(), text.end()), false);
  }
  struct Message {
    std::string bytes;
    bool binary = false;
  };
  // The next message; nullopt when the stream failed or closed (why: `error`).
  std::optional<Message> read() {
    buffer.consume(buffer.size());
    error = await(io, [&](auto h) {
      beast::get_lowest_layer(ws).expires_after(kTimeout);
      ws.async_read(buffer, h);
    });
    if (error) return std::nullopt;
    return Message{beast::buffers_to_string(buffer.data()), ws.got_binary()};
  }
  // The local port: the page's address as the server sees it.
  [[nodiscard]] std::uint16_t localPort() const {
    return beast::get_lowest_layer(ws).socket().local_endpoint().port();
  }

  asio::io_context io;
  websocket::stream<beast::tcp_stream> ws{io};
  websocket::response_type response;
  beast::flat_buffer buffer;
  beast::error_code error;

 private:
  std::uint16_t port_;
};

// Datagrams as a page sends them: a hello, a frame's fragments.
struct PageStream {
  Bytes datagram(const Payload& p) {
    header.sent_ns = 1'000'000'000 + 1'000'000 * std::int64_t{header.sequence};
    Bytes d = encode(header, p, {});
    ++header.sequence;
    return d;
  }
  Bytes hello() { return datagram(test::cameraHello("web page")); }
  std::vector<Bytes> frame(const Bytes& jpeg, std::uint32_t id) {
    std::vector<Bytes> out;
    for (const Fragment& f : fragment(jpeg, id, 5'000'000)) out.push_back(datagram(f));
    return out;
  }
  Header header{MessageType::Hello, 0, 0x5EB5EB, 1, 0};
};

Bytes joined(const std::vector<Bytes>& parts) {
  Bytes out;
  for (const Bytes& p : parts) out.insert(out.end(), p.begin(), p.end());
  return out;
}

std::string contentType(const http::response<http::string_body>& res) {
  return std::string(res[http::field::content_type]);
}

// --- the page's files ---------------------------------------------------------

TEST(WebServerFiles, RootServesIndexAsHtmlWithTheSecurityHeaders) {
  PageFolder folder;
  Served s(folder.root());
  HttpClient c(s.server.port());
  const auto res = c.get("/");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->result(), http::status::ok);
  EXPECT_EQ(res->body(), kIndex);
  EXPECT_TRUE(contentType(*res).starts_with("text/html")) << contentType(*res);
  EXPECT_NE(std::string((*res)["Content-Security-Policy"]).find("default-src 'self'"),
            std::string::npos);
  EXPECT_EQ((*res)["X-Content-Type-Options"], "nosniff");
  const auto index = c.get("/index.html");  // the same connection, kept alive
  ASSERT_TRUE(index);
  EXPECT_EQ(index->body(), kIndex);
}

TEST(WebServerFiles, ScriptIsServedAsJavascript) {
  PageFolder folder;
  Served s(folder.root());
  HttpClient c(s.server.port());
  const auto res = c.get("/sender.js");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->result(), http::status::ok);
  EXPECT_EQ(res->body(), kScript);
  EXPECT_TRUE(contentType(*res).starts_with("text/javascript")) << contentType(*res);
}

TEST(WebServerFiles, HeadGivesTheLengthWithoutABody) {
  PageFolder folder;
  Served s(folder.root());
  HttpClient c(s.server.port());
  const auto head = c.request(http::verb::head, "/sender.js");
  ASSERT_TRUE(head);
  EXPECT_EQ(head->result(), http::status::ok);
  EXPECT_EQ((*head)[http::field::content_length], std::to_string(kScript.size()));
  EXPECT_TRUE(head->body().empty());
  // Had a body followed, this response would begin with it and not parse.
  const auto next = c.get("/");
  ASSERT_TRUE(next);
  EXPECT_EQ(next->result(), http::status::ok);
  EXPECT_EQ(next->body(), kIndex);
}

TEST(WebServerFiles, BundledPageFolderIsServed) {
  Served s(std::string(MICROSNAP_TEST_ASSETS) + "/web");
  HttpClient c(s.server.port());
  for (const std::string name : {"/", "/sender.js", "/protocol.js", "/style.css"}) {
    const auto res = c.get(name);
    ASSERT_TRUE(res) << name;
    EXPECT_EQ(res->result(), http::status::ok) << name;
    EXPECT_FALSE(res->body().empty()) << name;
  }
}

TEST(WebServerFiles, OnlyThePlainFilesOfTheFolderAreFound) {
  PageFolder folder;
  Served s(folder.root());
  HttpClient c(s.server.port());
  const std::vector<std::string> refused = {"/missing.js",  "/../etc/passwd", "/%2e%2e/x",
                                            "/.hidden.js",  "/sub/inner.js",  "/notes.txt",
                                            "//etc/passwd", "/sender.js/"};
  for (const std::string& target : refused) {
    const auto res = c.get(target);
    ASSERT_TRUE(res) << target;
    EXPECT_EQ(res->result(), http::status::not_found) << target;
    EXPECT_EQ(res->body().find("inner"), std::string::npos) << target;
  }
  EXPECT_EQ(s.stats().notFound, refused.size());
}

TEST(WebServerFiles, PostIsNotAllowed) {
  PageFolder folder;
  Served s(folder.root());
  HttpClient c(s.server.port());
  const auto res = c.request(http::verb::post, "/");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->result(), http::status::method_not_allowed);
  EXPECT_EQ(s.stats().badRequests, 1u);
}

// --- bounded requests ------------------------------------------------------------

// The response to a raw request, or nullopt when the server closed instead.
std::optional<http::response<http::string_body>> rawExchange(HttpClient& c,
                                                             const std::string& text) {
  if (c.sendRaw(text)) return std::nullopt;
  http::response_parser<http::string_body> parser;
  if (c.read(parser)) return std::nullopt;
  return parser.release();
}

TEST(WebServerBounds, RequestWithABodyIsRefused) {
  PageFolder folder;
  Served s(folder.root());
  const std::vector<std::string> requests = {
      "GET / HTTP/1.1\r\nHost: x\r\nContent-Length: 10\r\n\r\n0123456789",
      "GET / HTTP/1.1\r\nHost: x\r\nTransfer-Encoding: chunked\r\n\r\n5\r\nhello\r\n0\r\n\r\n"};
  std::uint64_t refused = 0;
  for (const std::string& text : requests) {
    HttpClient c(s.server.port());
    const auto res = rawExchange(c, text);
    if (res) {
      EXPECT_EQ(res->result(), http::status::bad_request) << text;
    }
    ++refused;
    EXPECT_TRUE(waitFor([&] { return s.stats().badRequests == refused; })) << text;
    EXPECT_NE(s.stats().lastRefusal.find("HTTP request"), std::string::npos)
        << s.stats().lastRefusal;
  }
}

TEST(WebServerBounds, HeaderBeyondEightKibIsRefusedAndTheServerCarriesOn) {
  PageFolder folder;
  Served s(folder.root());
  {
    HttpClient c(s.server.port());
    const auto res = rawExchange(
        c, "GET / HTTP/1.1\r\nHost: x\r\nX-Big: " + std::string(9000, 'a') + "\r\n\r\n");
    if (res) {
      EXPECT_EQ(res->result(), http::status::bad_request);
    }
    EXPECT_TRUE(waitFor([&] { return s.stats().badRequests == 1; }));
  }
  HttpClient after(s.server.port());
  const auto res = after.get("/");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->body(), kIndex);
}

TEST(WebServerBounds, GarbageRequestIsABadRequest) {
  PageFolder folder;
  Served s(folder.root());
  HttpClient c(s.server.port());
  const auto res = rawExchange(c, "\x01\x02 not http at all\r\n\r\n");
  if (res) {
    EXPECT_EQ(res->result(), http::status::bad_request);
  }
  EXPECT_TRUE(waitFor([&] { return s.stats().badRequests == 1; }));
}

// Whether the peer of `fd` has closed (a read would give end of file).
bool closedByPeer(int fd) {
  pollfd p{fd, POLLIN, 0};
  if (::poll(&p, 1, 0) != 1) return false;
  char byte = 0;
  return ::recv(fd, &byte, 1, MSG_PEEK | MSG_DONTWAIT) == 0;
}

TEST(WebServerBounds, ConnectionsBeyondTheLimitAreClosedAndCounted) {
  PageFolder folder;
  Served s(folder.root());
  asio::io_context io;
  std::vector<tcp::socket> sockets;
  for (int i = 0; i < kMaxWebConnections + 2; ++i) {
    sockets.emplace_back(io);
    sockets.back().connect(loopback(s.server.port()));  // loopback: the kernel accepts at once
  }
  ASSERT_TRUE(waitFor([&] {
    const WebStats st = s.stats();
    return st.connections == static_cast<std::uint64_t>(kMaxWebConnections) &&
           st.connectionsRefused == 2;
  })) << s.stats().json();
  EXPECT_NE(s.stats().lastRefusal.find("beyond"), std::string::npos) << s.stats().lastRefusal;
  EXPECT_TRUE(waitFor([&] {
    int closed = 0;
    for (auto& socket : sockets) closed += closedByPeer(socket.native_handle()) ? 1 : 0;
    return closed == 2;
  }));
}

// --- start() refuses --------------------------------------------------------------

std::string startFailure(WebConfig config) {
  asio::io_context io;
  WebServer server(io, std::move(config), [](std::span<const std::uint8_t>, const PeerAddress&) {});
  try {
    server.start();
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST(WebServerStart, MissingFolderIsNamed) {
  PageFolder folder;
  const std::string missing = folder.root() + "/no-such-folder";
  const std::string why = startFailure(plainConfig(missing));
  EXPECT_NE(why.find(missing), std::string::npos) << why;
  EXPECT_NE(why.find("not a folder"), std::string::npos) << why;
}

TEST(WebServerStart, FolderWithoutIndexIsNamed) {
  test::TempDir dir;
  test::writeText(dir.path() / "sender.js", kScript);
  const std::string why = startFailure(plainConfig(dir.path().string()));
  EXPECT_NE(why.find(dir.path().string()), std::string::npos) << why;
  EXPECT_NE(why.find("index.html"), std::string::npos) << why;
}

TEST(WebServerStart, PlainHttpOnAnAddressOtherThanLoopbackIsRefused) {
  PageFolder folder;
  for (const std::string address : {"0.0.0.0", "::"}) {
    WebConfig c = plainConfig(folder.root());
    c.bindAddress = address;
    const std::string why = startFailure(c);
    EXPECT_NE(why.find("127.0.0.1"), std::string::npos) << why;
    EXPECT_NE(why.find("without TLS"), std::string::npos) << why;
  }
}

TEST(WebServerStart, BindAddressThatIsNoAddressIsNamed) {
  PageFolder folder;
  WebConfig c = plainConfig(folder.root());
  c.bindAddress = "localhost-ish";
  const std::string why = startFailure(c);
  EXPECT_NE(why.find("'localhost-ish' is not an IP address"), std::string::npos) << why;
}

// --- the WebSocket's upgrade ----------------------------------------------------------

struct Refusal {
  beast::error_code error;
  unsigned status = 0;
};

Refusal upgradeAt(Served& s, const std::string& target, const std::optional<std::string>& origin) {
  PageClient page(s.server.port());
  const auto ec = page.open(target, origin);
  return {ec, page.response.result_int()};
}

TEST(WebServerUpgrade, WithoutTheTokenIsForbidden) {
  PageFolder folder;
  Served s(folder.root());
  const std::string origin = "http://" + hostOf(s.server.port());
  const Refusal r = upgradeAt(s, "/stream", origin);
  EXPECT_TRUE(r.error);
  EXPECT_EQ(r.status, 403u);
  const WebStats st = s.stats();
  EXPECT_EQ(st.upgradesRefused, 1u);
  EXPECT_EQ(st.websockets, 0u);
  EXPECT_NE(st.lastRefusal.find("token"), std::string::npos) << st.lastRefusal;
}

TEST(WebServerUpgrade, WithAWrongTokenIsForbidden) {
  PageFolder folder;
  Served s(folder.root());
  const std::string origin = "http://" + hostOf(s.server.port());
  const std::vector<std::string> targets = {"/stream?token=wrong", "/stream?token=" + kToken + "x",
                                            "/stream?token=", "/stream?xtoken=" + kToken};
  for (const std::string& target : targets) {
    const Refusal r = upgradeAt(s, target, origin);
    EXPECT_EQ(r.status, 403u) << target;
  }
  const WebStats st = s.stats();
  EXPECT_EQ(st.upgradesRefused, 4u);
  EXPECT_EQ(st.websockets, 0u);
  EXPECT_NE(st.lastRefusal.find("token"), std::string::npos) << st.lastRefusal;
}

TEST(WebServerUpgrade, FromAnotherOriginIsForbidden) {
  PageFolder folder;
  Served s(folder.root());
  const std::string host = hostOf(s.server.port());
  const std::string target = "/stream?token=" + kToken;
  const std::vector<std::optional<std::string>> origins = {"http://evil.example", "https://" + host,
                                                           "http://" + host + ".evil.example",
                                                           "null", std::nullopt};
  for (const auto& origin : origins) {
    const Refusal r = upgradeAt(s, target, origin);
    EXPECT_EQ(r.status, 403u) << origin.value_or("(no Origin)");
  }
  const WebStats st = s.stats();
  EXPECT_EQ(st.upgradesRefused, origins.size());
  EXPECT_EQ(st.websockets, 0u);
  EXPECT_NE(st.lastRefusal.find("origin"), std::string::npos) << st.lastRefusal;
}

TEST(WebServerUpgrade, AtAnotherPathIsForbidden) {
  PageFolder folder;
  Served s(folder.root());
  const Refusal r = upgradeAt(s, "/other?token=" + kToken, "http://" + hostOf(s.server.port()));
  EXPECT_EQ(r.status, 403u);
  const WebStats st = s.stats();
  EXPECT_EQ(st.upgradesRefused, 1u);
  EXPECT_NE(st.lastRefusal.find("only /stream"), std::string::npos) << st.lastRefusal;
}

TEST(WebServerUpgrade, WithTheTokenAndTheServersOriginIsAccepted) {
  PageFolder folder;
  Served s(folder.root());
  PageClient page(s.server.port());
  ASSERT_FALSE(page.open()) << page.response;
  EXPECT_EQ(page.response.result(), http::status::switching_protocols);
  const WebStats st = s.stats();
  EXPECT_EQ(st.websockets, 1u);
  EXPECT_EQ(st.websocketsOpen, 1);
  EXPECT_EQ(st.upgradesRefused, 0u);
}

TEST(WebServerUpgrade, PagesBeyondTheLimitAreForbidden) {
  PageFolder folder;
  Served s(folder.root());
  std::vector<std::unique_ptr<PageClient>> pages;
  for (int i = 0; i < kMaxWebSockets; ++i) {
    pages.push_back(std::make_unique<PageClient>(s.server.port()));
    ASSERT_FALSE(pages.back()->open()) << "page " << i;
  }
  PageClient extra(s.server.port());
  EXPECT_TRUE(extra.open());
  EXPECT_EQ(extra.response.result_int(), 403u);
  const WebStats st = s.stats();
  EXPECT_EQ(st.websocketsOpen, kMaxWebSockets);
  EXPECT_EQ(st.upgradesRefused, 1u);
  EXPECT_NE(st.lastRefusal.find("pages"), std::string::npos) << st.lastRefusal;
}

TEST(WebServerUpgrade, PageThatGoesIsNoLongerOpen) {
  PageFolder folder;
  Served s(folder.root());
  {
    PageClient page(s.server.port());
    ASSERT_FALSE(page.open());
    ASSERT_FALSE(
        await(page.io, [&](auto h) { page.ws.async_close(websocket::close_code::normal, h); }));
  }
  EXPECT_TRUE(waitFor([&] { return s.stats().websocketsOpen == 0; }));
  EXPECT_EQ(s.stats().websockets, 1u);
}

// --- datagrams from the page ----------------------------------------------------------------

TEST(WebServerMessages, BinaryMessageOfOneDatagramReachesTheSink) {
  PageFolder folder;
  Served s(folder.root());
  PageClient page(s.server.port());
  ASSERT_FALSE(page.open());
  PageStream stream;
  const Bytes hello = stream.hello();
  ASSERT_FALSE(page.send(hello));
  ASSERT_TRUE(waitFor([&] { return s.received().size() == 1; }));
  const auto got = s.received();
  EXPECT_EQ(got[0].bytes, hello);
  EXPECT_EQ(got[0].from.addressText(), "127.0.0.1");
  EXPECT_EQ(got[0].from.port, page.localPort());
  const WebStats st = s.stats();
  EXPECT_EQ(st.messages, 1u);
  EXPECT_EQ(st.messageBytes, hello.size());
  EXPECT_TRUE(s.onServer([&] { return s.server.isPage(got[0].from); }));
}

TEST(WebServerMessages, MessageOfSeveralDatagramsReachesTheSinkOneByOne) {
  PageFolder folder;
  Served s(folder.root());
  PageClient page(s.server.port());
  ASSERT_FALSE(page.open());
  PageStream stream;
  std::mt19937 rng(7);
  std::vector<Bytes> datagrams = {stream.hello()};
  for (Bytes& d : stream.frame(test::randomBytes(rng, 3 * kMaxFragmentData + 100), 0)) {
    datagrams.push_back(std::move(d));
  }
  ASSERT_EQ(datagrams.size(), 5u);
  ASSERT_FALSE(page.send(joined(datagrams)));
  ASSERT_TRUE(waitFor([&] { return s.received().size() == datagrams.size(); }));
  const auto got = s.received();
  for (std::size_t i = 0; i < datagrams.size(); ++i) EXPECT_EQ(got[i].bytes, datagrams[i]) << i;
  EXPECT_EQ(s.stats().messages, 1u);
}

TEST(WebServerMessages, TextMessageIsRefusedAndThePageStaysOpen) {
  PageFolder folder;
  Served s(folder.root());
  PageClient page(s.server.port());
  ASSERT_FALSE(page.open());
  PageStream stream;
  ASSERT_FALSE(page.sendText("{\"hello\": \"as text\"}"));
  ASSERT_TRUE(waitFor([&] { return s.stats().messagesRefused == 1; }));
  EXPECT_NE(s.stats().lastRefusal.find("text"), std::string::npos) << s.stats().lastRefusal;
  // Still read: a binary message after it reaches the sink, and only that one.
  const Bytes hello = stream.hello();
  ASSERT_FALSE(page.send(hello));
  ASSERT_TRUE(waitFor([&] { return s.received().size() == 1; }));
  EXPECT_EQ(s.received()[0].bytes, hello);
  EXPECT_EQ(s.stats().websocketsOpen, 1);
}

// Not UTF-8, a text message fails Beast's validation: the page is closed
// (close code 1007), counted with the reason, and the server carries on.
TEST(WebServerMessages, TextMessageThatIsNotUtf8ClosesThePage) {
  PageFolder folder;
  Served s(folder.root());
  PageClient page(s.server.port());
  ASSERT_FALSE(page.open());
  page.send(Bytes{0xC3, 0x28, 0xFF, 0xFE}, false);
  EXPECT_FALSE(page.read());
  EXPECT_TRUE(waitFor([&] { return s.stats().websocketsOpen == 0; })) << s.stats().json();
  EXPECT_TRUE(s.received().empty());
  EXPECT_EQ(s.stats().messagesRefused, 1u);
  EXPECT_NE(s.stats().lastRefusal.find("WebSocket: "), std::string::npos) << s.stats().lastRefusal;
  PageClient next(s.server.port());
  EXPECT_FALSE(next.open());
}

TEST(WebServerMessages, MessageBeyondTheLimitClosesThePageAndIsCounted) {
  PageFolder folder;
  Served s(folder.root());
  PageClient page(s.server.port());
  ASSERT_FALSE(page.open());
  page.send(Bytes(kMaxWebMessageBytes + 1, 0));  // the server may close before it is all sent
  // The server's close (too big), or the end of the connection: no message.
  EXPECT_FALSE(page.read());
  EXPECT_TRUE(waitFor([&] { return s.stats().websocketsOpen == 0; })) << s.stats().json();
  EXPECT_TRUE(s.received().empty());
  const WebStats st = s.stats();
  EXPECT_EQ(st.messagesRefused, 1u) << st.json();
  EXPECT_NE(st.lastRefusal.find("beyond"), std::string::npos) << st.json();
}

TEST(WebServerMessages, MessageAtTheLimitIsTaken) {
  PageFolder folder;
  Served s(folder.root());
  PageClient page(s.server.port());
  ASSERT_FALSE(page.open());
  ASSERT_FALSE(page.send(Bytes(kMaxWebMessageBytes, 0)));
  ASSERT_TRUE(waitFor([&] { return s.stats().messages == 1; })) << s.stats().json();
  EXPECT_EQ(s.stats().messagesRefused, 0u);
  EXPECT_EQ(s.stats().websocketsOpen, 1);
}

// --- answers and text to the page ---------------------------------------------------------------

TEST(WebServerAnswers, AnswerGoesToThePageItIsForAsBinary) {
  PageFolder folder;
  Served s(folder.root());
  PageClient page(s.server.port());
  ASSERT_FALSE(page.open());
  PageStream stream;
  ASSERT_FALSE(page.send(stream.hello()));
  ASSERT_TRUE(waitFor([&] { return s.received().size() == 1; }));
  const PeerAddress from = s.received()[0].from;
  const Bytes answer = {1, 2, 3, 4, 5};
  EXPECT_TRUE(s.onServer([&] { return s.server.answer(answer, from); }));
  PeerAddress elsewhere = from;
  ++elsewhere.port;
  EXPECT_FALSE(s.onServer([&] { return s.server.answer(answer, elsewhere); }));
  const auto got = page.read();
  ASSERT_TRUE(got) << page.error.message();
  EXPECT_TRUE(got->binary);
  EXPECT_EQ(got->bytes, std::string(answer.begin(), answer.end()));
}

// The server's handshake is over once the page's messages are read: a
// datagram from each page has reached the sink.  (Text sent before then may
// not reach it: see TextBroadcastDuringTheHandshakeIsNotSent.)
void untilReading(Served& s, std::initializer_list<PageClient*> pages) {
  std::size_t sent = s.received().size();
  for (PageClient* page : pages) {
    ASSERT_FALSE(page->send(Bytes{0xAB}));
    ++sent;
    ASSERT_TRUE(waitFor([&] { return s.received().size() == sent; }));
  }
}

TEST(WebServerAnswers, BroadcastGoesToEveryPageAsText) {
  PageFolder folder;
  Served s(folder.root());
  PageClient a(s.server.port()), b(s.server.port());
  ASSERT_FALSE(a.open());
  ASSERT_FALSE(b.open());
  untilReading(s, {&a, &b});
  s.onServer([&] { s.server.broadcast("{\"frame\": 1}"); });
  for (PageClient* page : {&a, &b}) {
    const auto got = page->read();
    ASSERT_TRUE(got) << page->error.message();
    EXPECT_FALSE(got->binary);
    EXPECT_EQ(got->bytes, "{\"frame\": 1}");
  }
  EXPECT_TRUE(waitFor([&] { return s.stats().textSent == 2; }))
      << s.stats().json();  // counted once written
}

// Text broadcast while a page's handshake is still under way is not sent to
// it: until its 101 response has gone, Beast's stream would write it in the
// client's (masked) form, which the page (Beast here, a browser alike) takes
// as a broken connection.  The page opens, and the next broadcast is the
// first text it reads.  Made certain by a handler that re-posts itself on the
// server's thread until the connection is counted open: it runs before the
// handshake write's completion.
TEST(WebServerAnswers, TextBroadcastDuringTheHandshakeIsNotSent) {
  PageFolder folder;
  Served s(folder.root());
  struct Poller {
    explicit Poller(Served& served) : s(served) {}
    Served& s;
    std::chrono::steady_clock::time_point deadline = std::chrono::steady_clock::now() + kTimeout;
    std::atomic<bool> finished{false}, broadcast{false};
  };
  auto poller = std::make_shared<Poller>(s);
  std::function<void()> poll;
  poll = [poller, &poll] {
    if (poller->s.server.stats().websocketsOpen == 0 &&
        std::chrono::steady_clock::now() < poller->deadline) {
      asio::post(poller->s.io, poll);
      return;
    }
    if (poller->s.server.stats().websocketsOpen == 1) {
      poller->s.server.broadcast("early");
      poller->broadcast = true;
    }
    poller->finished = true;
  };
  asio::post(s.io, poll);
  PageClient page(s.server.port());
  const auto opened = page.open();
  ASSERT_TRUE(waitFor([&] { return poller->finished.load(); }));
  ASSERT_FALSE(opened) << opened.message();
  ASSERT_TRUE(poller->broadcast);
  untilReading(s, {&page});
  s.onServer([&] { s.server.broadcast("later"); });
  const auto got = page.read();
  ASSERT_TRUE(got) << page.error.message();
  EXPECT_FALSE(got->binary);
  EXPECT_EQ(got->bytes, "later");
}

// --- splitDatagrams
// ---------------------------------------------------------------------------------

std::vector<std::size_t> sizesOf(const std::vector<std::span<const std::uint8_t>>& pieces) {
  std::vector<std::size_t> out;
  for (const auto& p : pieces) out.push_back(p.size());
  return out;
}

TEST(WebSplitDatagrams, EmptyMessageHoldsNone) {
  EXPECT_TRUE(splitDatagrams({}).empty());
}

TEST(WebSplitDatagrams, TwoDatagramsAreTwoPiecesOfTheirSizes) {
  PageStream stream;
  const Bytes hello = stream.hello();
  const Bytes frame = stream.frame(Bytes(500, 7), 0).at(0);
  const Bytes message = joined({hello, frame});
  const auto pieces = splitDatagrams(message);
  ASSERT_EQ(sizesOf(pieces), (std::vector<std::size_t>{hello.size(), frame.size()}));
  EXPECT_EQ(pieces[0].data(), message.data());
  EXPECT_TRUE(decode(pieces[0], {}).message);
  EXPECT_TRUE(decode(pieces[1], {}).message);
}

TEST(WebSplitDatagrams, TaggedDatagramIncludesItsTag) {
  PageStream stream;
  const Key key{Bytes(32, 0x42)};
  const Bytes tagged = encode(stream.header, test::cameraHello("tagged"), key);
  ASSERT_TRUE(tagged[6] & kFlagAuthenticated);
  const Bytes plain = stream.hello();
  const Bytes message = joined({tagged, plain});
  const auto pieces = splitDatagrams(message);
  ASSERT_EQ(sizesOf(pieces), (std::vector<std::size_t>{tagged.size(), plain.size()}));
  const Decoded d = decode(pieces[0], key);
  EXPECT_TRUE(d.message) << rejectName(d.reject) << " " << d.detail;
}

TEST(WebSplitDatagrams, TrailingPieceShorterThanAHeaderIsOnePiece) {
  PageStream stream;
  const Bytes hello = stream.hello();
  const Bytes message = joined({hello, Bytes(10, 0xAB)});
  const auto pieces = splitDatagrams(message);
  ASSERT_EQ(sizesOf(pieces), (std::vector<std::size_t>{hello.size(), 10}));
  EXPECT_EQ(decode(pieces[1], {}).reject, Reject::Truncated);
}

TEST(WebSplitDatagrams, HeaderClaimingMoreThanIsLeftGoesWhole) {
  PageStream stream;
  const Bytes hello = stream.hello();
  Bytes cut = stream.hello();
  cut.resize(cut.size() - 5);
  const Bytes message = joined({hello, cut});
  const auto pieces = splitDatagrams(message);
  ASSERT_EQ(sizesOf(pieces), (std::vector<std::size_t>{hello.size(), cut.size()}));
  const Decoded d = decode(pieces[1], {});
  EXPECT_FALSE(d.message);
  EXPECT_EQ(d.reject, Reject::Truncated);
}

TEST(WebSplitDatagrams, HeaderClaimingBeyondADatagramsSizeTakesTheRest) {
  PageStream stream;
  Bytes big = stream.frame(Bytes(kMaxFragmentData, 3), 0).at(0);
  ASSERT_LE(big.size(), kMaxDatagramBytes);
  const std::size_t claimed = kMaxDatagramBytes;  // header + this payload > kMaxDatagramBytes
  big[24] = static_cast<std::uint8_t>(claimed & 0xFF);
  big[25] = static_cast<std::uint8_t>(claimed >> 8);
  const Bytes after = stream.hello();
  const Bytes message = joined({stream.hello(), big, after, after});
  const auto pieces = splitDatagrams(message);
  ASSERT_EQ(pieces.size(), 2u);
  EXPECT_EQ(pieces[1].size(), big.size() + 2 * after.size());
  EXPECT_EQ(pieces[0].size() + pieces[1].size(), message.size());
  EXPECT_EQ(decode(pieces[1], {}).reject, Reject::Oversize);
}

TEST(WebSplitDatagrams, PiecesCoverTheMessageWhateverItHolds) {
  std::mt19937 rng(11);
  for (int round = 0; round < 200; ++round) {
    const Bytes message =
        test::randomBytes(rng, std::uniform_int_distribution<std::size_t>(0, 5000)(rng));
    const auto pieces = splitDatagrams(message);
    std::size_t covered = 0;
    for (const auto& p : pieces) {
      ASSERT_EQ(p.data(), message.data() + covered);
      ASSERT_FALSE(p.empty());
      covered += p.size();
    }
    EXPECT_EQ(covered, message.size());
  }
}

// --- through a Receiver
// ---------------------------------------------------------------------------------

// A Receiver serving the page (UDP and web on free ports), and its queue.
struct ReceiverWithPage {
  explicit ReceiverWithPage(const std::string& root)
      : queue(64, HandoffQueue::Policy::NewestWins, 1 << 16), receiver(config(root), queue) {
    receiver.start();
  }
  static ReceiverConfig config(const std::string& root) {
    ReceiverConfig c;
    c.bindAddress = "127.0.0.1";
    c.port = 0;
    c.web = plainConfig(root);
    return c;
  }
  [[nodiscard]] std::uint16_t webPort() const { return receiver.web()->port(); }
  // The next item of the kind wanted, skipping others (at most kTimeout).
  template <typename Item>
  std::optional<Item> next() {
    const auto deadline = std::chrono::steady_clock::now() + kTimeout;
    while (std::chrono::steady_clock::now() < deadline) {
      auto item = queue.pop(std::chrono::milliseconds(50));
      if (!item) continue;
      if (auto* wanted = std::get_if<Item>(&*item)) return std::move(*wanted);
    }
    return std::nullopt;
  }
  HandoffQueue queue;
  Receiver receiver;
};

TEST(WebReceiver, PagesDatagramsBecomeAHelloAndAFrame) {
  PageFolder folder;
  ReceiverWithPage r(folder.root());
  ASSERT_TRUE(r.receiver.web());
  EXPECT_EQ(r.receiver.web()->token(), kToken);
  EXPECT_EQ(r.receiver.web()->url(), "http://" + hostOf(r.webPort()));
  PageClient page(r.webPort());
  ASSERT_FALSE(page.open());
  PageStream stream;
  std::mt19937 rng(3);
  const Bytes jpeg = test::randomBytes(rng, 2 * kMaxFragmentData + 17);
  ASSERT_FALSE(page.send(stream.hello()));
  ASSERT_FALSE(page.send(joined(stream.frame(jpeg, 0))));
  const auto hello = r.next<HelloItem>();
  ASSERT_TRUE(hello);
  EXPECT_EQ(hello->hello.name, "web page");
  EXPECT_EQ(hello->session, stream.header.session);
  EXPECT_EQ(hello->sender, "127.0.0.1:" + std::to_string(page.localPort()));
  const auto frame = r.next<FrameItem>();
  ASSERT_TRUE(frame);
  EXPECT_EQ(frame->frameId, 0u);
  EXPECT_TRUE(frame->bytes == jpeg);
}

TEST(WebReceiver, StatsSayTheSenderIsAPage) {
  PageFolder folder;
  ReceiverWithPage r(folder.root());
  PageClient page(r.webPort());
  ASSERT_FALSE(page.open());
  PageStream stream;
  ASSERT_FALSE(page.send(stream.hello()));
  ASSERT_TRUE(r.next<HelloItem>());
  ASSERT_TRUE(waitFor([&] { return r.receiver.stats().senderIsPage; }));
  const ReceiverStats st = r.receiver.stats();
  ASSERT_TRUE(st.web);
  EXPECT_EQ(st.web->websocketsOpen, 1);
  const auto lines = st.lines();
  ASSERT_GE(lines.size(), 2u);
  EXPECT_NE(lines[0].find("(web page, WebSocket)"), std::string::npos) << lines[0];
  EXPECT_NE(lines[0].find("web page at 127.0.0.1:"), std::string::npos) << lines[0];
  EXPECT_TRUE(lines[1].starts_with("web: 1 page connected")) << lines[1];
  EXPECT_NE(st.json().find("\"sender_transport\": \"websocket\""), std::string::npos) << st.json();
}

TEST(WebReceiver, UdpSenderIsNotAPage) {
  PageFolder folder;
  ReceiverWithPage r(folder.root());
  asio::io_context io;
  asio::ip::udp::socket udp(io, asio::ip::udp::endpoint(asio::ip::make_address("127.0.0.1"), 0));
  PageStream stream;
  const asio::ip::udp::endpoint to(asio::ip::make_address("127.0.0.1"), r.receiver.port());
  // Loopback may drop a datagram: the hello is sent until it is taken.
  ASSERT_TRUE(waitFor([&] {
    udp.send_to(asio::buffer(stream.hello()), to);
    return r.receiver.stats().hellos > 0 && !r.receiver.stats().sender.empty();
  }));
  const ReceiverStats st = r.receiver.stats();
  EXPECT_FALSE(st.senderIsPage);
  EXPECT_NE(st.lines()[0].find("(UDP)"), std::string::npos) << st.lines()[0];
  EXPECT_NE(st.json().find("\"sender_transport\": \"udp\""), std::string::npos);
  EXPECT_TRUE(st.lines()[1].starts_with("web: 0 pages connected")) << st.lines()[1];
}

TEST(WebReceiver, LineToPagesArrivesAsText) {
  PageFolder folder;
  ReceiverWithPage r(folder.root());
  PageClient page(r.webPort());
  ASSERT_FALSE(page.open());
  // Once the server reads the page (its handshake is over: see
  // TextBroadcastDuringTheHandshakeIsAServerFrame), a byte of no datagram.
  ASSERT_FALSE(page.send(Bytes{0xAB}));
  ASSERT_TRUE(
      waitFor([&] { return r.receiver.stats().web && r.receiver.stats().web->messages == 1; }));
  r.receiver.toPages("{\"frame\": 7, \"guidance\": null}");
  const auto got = page.read();
  ASSERT_TRUE(got) << page.error.message();
  EXPECT_FALSE(got->binary);
  EXPECT_EQ(got->bytes, "{\"frame\": 7, \"guidance\": null}");
}

TEST(WebReceiver, CoresAnswerArrivesAtThePageAsBinary) {
  PageFolder folder;
  ReceiverWithPage r(folder.root());
  PageClient page(r.webPort());
  ASSERT_FALSE(page.open());
  PageStream stream;
  ASSERT_FALSE(page.send(stream.hello()));
  ASSERT_FALSE(page.send(joined(stream.frame(Bytes(900, 1), 0))));
  // A session is active: a Report comes every 200 ms, over the WebSocket.
  const auto got = page.read();
  ASSERT_TRUE(got) << page.error.message();
  ASSERT_TRUE(got->binary);
  const Bytes bytes(got->bytes.begin(), got->bytes.end());
  const Decoded d = decode(bytes, {});
  ASSERT_TRUE(d.message) << rejectName(d.reject) << " " << d.detail;
  EXPECT_EQ(d.message->header.session, stream.header.session);
  EXPECT_TRUE(d.message->header.type == MessageType::Report ||
              d.message->header.type == MessageType::Nack);
  EXPECT_TRUE(waitFor([&] { return r.receiver.stats().reportsSent > 0; }));
}

TEST(WebReceiver, StopClosesThePage) {
  PageFolder folder;
  ReceiverWithPage r(folder.root());
  PageClient page(r.webPort());
  ASSERT_FALSE(page.open());
  r.receiver.stop();
  EXPECT_FALSE(page.read());
}

}  // namespace microsnap::net::web_server_test
