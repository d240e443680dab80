#include "app/stream/session_rule.h"

#include "app/pipeline/pipeline.h"
#include "app/stream/stream_processor.h"

namespace microsnap::app {

std::string helloProblem(const net::Hello& h) {
  return Pipeline::problemWith(cameraOf(h), originOf(h), h.radtan ? &h.distortion : nullptr);
}

SessionRule::Decision SessionRule::onHello(const net::HelloItem& item, bool mapped) {
  const net::Hello& h = item.hello;
  if (hello_ && !item.replacesSession) return {Hello::Ignored, {}};
  if (std::string why = helloProblem(h); !why.empty()) {
    if (hello_) keptOut_ = true;  // a new session whose items cannot be mapped
    return {Hello::Refused, std::move(why)};
  }
  if (!hello_) {
    hello_ = h;
    keptOut_ = false;
    return {Hello::Start, {}};
  }
  if (net::sameCamera(*hello_, h)) {
    keptOut_ = false;
    return {Hello::Continue, {}};
  }
  if (!mapped) {
    hello_ = h;
    keptOut_ = false;
    return {Hello::Restart, {}};
  }
  keptOut_ = true;
  return {Hello::OtherCamera, {}};
}

}  // namespace microsnap::app
