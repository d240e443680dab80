// microsnap relay: a UDP relay through a lossy link (net::LinkProxy) between
// microsnap-send and microsnap live, to measure the stream on a WLAN's loss
// with the real programs.
#include <chrono>
#include <csignal>
#include <iostream>
#include <thread>

#include "app/cli/commands.h"
#include "net/address.h"
#include "net/link_proxy.h"

namespace microsnap::app {

namespace {

volatile std::sig_atomic_t gRelayStop = 0;
void onRelaySignal(int) { gRelayStop = 1; }

net::LinkSpec linkOption(const Options& o, const std::string& name, const std::string& fallback) {
  try {
    return net::LinkSpec::parse(o.text(name, fallback));
  } catch (const std::invalid_argument& e) {
    throw UsageError("microsnap relay: --" + name + ": " + e.what());
  }
}

}  // namespace

int runRelay(const std::vector<std::string>& args) {
  const Options o("microsnap relay", args, {"listen", "to", "link", "back", "seconds"}, {});
  net::LinkProxyConfig c;
  try {
    std::string listen = o.text("listen", "127.0.0.1:5601");
    if (listen.find_first_not_of("0123456789") == std::string::npos) listen = "127.0.0.1:" + listen;
    const net::HostPort l = net::parseHostPort(listen);
    c.listenHost = l.host;
    c.listenPort = l.port;
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("microsnap relay: --listen: ") + e.what());
  }
  try {
    const net::HostPort t = net::parseHostPort(o.text("to", "127.0.0.1:5600"));
    c.toHost = t.host;
    c.toPort = t.port;
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("microsnap relay: --to: ") + e.what());
  }
  c.forward = linkOption(o, "link", "none");
  // The answers' way: the same link, seeded apart, unless told otherwise.
  c.back = c.forward;
  c.back.seed = c.forward.seed + 1;
  if (o.has("back")) c.back = linkOption(o, "back", "none");
  const double seconds = o.real("seconds", 0, 0.001, 1e6);

  net::LinkProxy proxy(c);  // std::runtime_error naming what it cannot bind or resolve
  std::cerr << "relaying " << c.listenHost << ":" << proxy.port() << " -> " << c.toHost << ":"
            << c.toPort << " through " << c.forward.toString() << " (answers through "
            << c.back.toString() << "); " << (seconds > 0 ? "" : "Ctrl-C to stop") << std::endl;
  gRelayStop = 0;
  std::signal(SIGINT, onRelaySignal);
  std::signal(SIGTERM, onRelaySignal);
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (!gRelayStop && (seconds <= 0 || std::chrono::steady_clock::now() < until)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  std::cout << "{\"relay\": " << proxy.json() << "}" << std::endl;
  return 0;
}

}  // namespace microsnap::app
