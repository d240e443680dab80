// A UDP relay through a lossy link, between real processes: datagrams that
// come to its port go on to a receiver through a LinkModel, and the
// receiver's answers come back to their sender through another (seeded
// apart).  `microsnap relay` runs one, so that `microsnap-send` and
// `microsnap live` can be measured on a WLAN's loss without a WLAN.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "net/link_model.h"

namespace microsnap::net {

struct LinkProxyConfig {
  std::string listenHost = "127.0.0.1";
  std::uint16_t listenPort = 0;  // 0: any free port (port() says which)
  std::string toHost = "127.0.0.1";
  std::uint16_t toPort = 5600;
  LinkSpec forward;  // sender to receiver
  LinkSpec back;     // the receiver's answers
};

class LinkProxy {
 public:
  // Binds the listening socket and resolves the target (throws
  // std::runtime_error naming them when it cannot); relays from the start.
  explicit LinkProxy(const LinkProxyConfig& config);
  ~LinkProxy();
  LinkProxy(const LinkProxy&) = delete;
  LinkProxy& operator=(const LinkProxy&) = delete;

  [[nodiscard]] std::uint16_t port() const;
  struct Counts {
    LinkModel::Counts forward, back;
    std::uint64_t forwardBytes = 0, backBytes = 0;  // delivered
    std::uint64_t senders = 0;                      // sender addresses seen (the latest gets answers)
  };
  [[nodiscard]] Counts counts() const;
  // One JSON object of the counts.
  [[nodiscard]] std::string json() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace microsnap::net
