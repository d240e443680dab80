// The payload codecs that live outside protocol.cpp: the receiver's answers
// (Nack, HelloAck, Report: answer_codec.cpp) and the sender's parity
// (answer_codec.cpp too, with the other small fixed layouts).  encode() and
// decode() in protocol.cpp dispatch to them.  Internal to net/.
#pragma once

#include <optional>
#include <string>

#include "net/protocol.h"
#include "net/wire.h"

namespace microsnap::net {

void encodePayload(wire::Writer& w, const Nack& n);
void encodePayload(wire::Writer& w, const HelloAck& a);
void encodePayload(wire::Writer& w, const Report& r);
void encodePayload(wire::Writer& w, const Parity& p);

// A value, or nothing and `why` says what was wrong.
std::optional<Nack> decodeNack(wire::Reader& r, std::string& why);
std::optional<HelloAck> decodeHelloAck(wire::Reader& r, std::string& why);
std::optional<Report> decodeReport(wire::Reader& r, std::string& why);
std::optional<Parity> decodeParity(wire::Reader& r, std::string& why);

}  // namespace microsnap::net
