#include "net/receiver_stats.h"

#include <numeric>
#include <sstream>

namespace microsnap::net {

namespace {

std::string jsonText(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      out += ' ';
    } else {
      out += c;
    }
  }
  return out + "\"";
}

std::string fixed(double v, int decimals) {
  std::ostringstream o;
  o.setf(std::ios::fixed);
  o.precision(decimals);
  o << v;
  return o.str();
}

}  // namespace

std::uint64_t ReceiverStats::rejectedTotal() const {
  return std::accumulate(rejected.begin(), rejected.end(), std::uint64_t{0});
}

std::uint64_t ReceiverStats::framesDroppedTotal() const {
  return std::accumulate(framesDropped.begin(), framesDropped.end(), std::uint64_t{0});
}

// The web server's counts as the receiver's summary shows them (beside
// ReceiverStats::json, whose text escaping they share).
std::string WebStats::json() const {
  auto n = [](std::uint64_t v) { return std::to_string(v); };
  return "{\"connections\": " + n(connections) +
         ", \"connections_refused\": " + n(connectionsRefused) +
         ", \"tls_handshakes_failed\": " + n(handshakesFailed) + ", \"requests\": " + n(requests) +
         ", \"not_found\": " + n(notFound) + ", \"bad_requests\": " + n(badRequests) +
         ", \"upgrades_refused\": " + n(upgradesRefused) + ", \"pages\": " + n(websockets) +
         ", \"pages_open\": " + std::to_string(websocketsOpen) + ", \"messages\": " + n(messages) +
         ", \"message_bytes\": " + n(messageBytes) +
         ", \"messages_refused\": " + n(messagesRefused) + ", \"text_sent\": " + n(textSent) +
         ", \"text_dropped\": " + n(textDropped) +
         ", \"last_refusal\": " + (lastRefusal.empty() ? "null" : jsonText(lastRefusal)) + "}";
}

std::string ReceiverStats::json() const {
  std::ostringstream o;
  o.precision(6);
  o << "{\"datagrams\": " << datagrams << ", \"bytes\": " << bytes << ", \"accepted\": " << accepted
    << ", \"rejected\": {";
  for (std::size_t i = 0; i < rejected.size(); ++i) {
    o << (i ? ", " : "") << "\"" << rejectName(static_cast<Reject>(i)) << "\": " << rejected[i];
  }
  o << "}, \"last_malformed\": " << (lastMalformed.empty() ? "null" : jsonText(lastMalformed))
    << ", \"unverified\": " << unverified << ", \"foreign_address\": " << foreignAddress
    << ", \"other_session\": " << otherSession << ", \"before_hello\": " << beforeHello
    << ", \"hellos\": " << hellos << ", \"sessions_followed\": " << sessionsFollowed
    << ", \"stale_hellos\": " << staleHellos << ", \"replayed\": " << replayed
    << ", \"bye\": " << (bye ? "true" : "false") << ", \"bye_frames_sent\": " << byeFramesSent
    << ", \"bye_gyro_sent\": " << byeGyroSent << ", \"bye_refused\": " << byeRefused
    << ", \"frames_complete\": " << framesComplete << ", \"frames_dropped\": {";
  for (std::size_t i = 0; i < framesDropped.size(); ++i) {
    o << (i ? ", " : "") << "\"" << frameDropName(static_cast<FrameDrop>(i))
      << "\": " << framesDropped[i];
  }
  o << "}, \"frames_unseen\": " << framesUnseen
    << ", \"fragments_implausible\": " << fragmentsImplausible
    << ", \"frame_rebases\": " << frameRebases
    << ", \"frames_queue_dropped\": " << framesQueueDropped << ", \"nacks_sent\": " << nacksSent
    << ", \"fragments_asked\": " << fragmentsAsked << ", \"frames_asked\": " << framesAsked
    << ", \"acks_sent\": " << acksSent << ", \"unbound\": " << unbound
    << ", \"parity_shards\": " << parityShards << ", \"fragments_rebuilt\": " << fragmentsRebuilt
    << ", \"parity_unneeded\": " << parityUnneeded << ", \"reports_sent\": " << reportsSent
    << ", \"link_loss\": " << linkLoss << ", \"link_delay_ms\": " << linkDelay_ms
    << ", \"link_frame_rate_hz\": " << linkFrameRate_hz
    << ", \"link_frame_bytes\": " << linkFrameBytes
    << ", \"nominal_frame_rate_hz\": " << nominalFrameRate_hz
    << ", \"duplicate_fragments\": " << duplicateFragments
    << ", \"stale_fragments\": " << staleFragments << ", \"gyro_readings\": " << gyroReadings
    << ", \"gyro_lost\": " << gyroLost << ", \"gyro_gaps\": " << gyroGaps
    << ", \"gyro_stale\": " << gyroStale << ", \"gyro_implausible\": " << gyroImplausible
    << ", \"gyro_rebases\": " << gyroRebases << ", \"has_gyro\": " << (hasGyro ? "true" : "false")
    << ", \"session\": " << session << ", \"sender\": " << jsonText(sender)
    << ", \"sender_name\": " << jsonText(senderName) << ", \"sender_transport\": "
    << (sender.empty() ? "null"
        : senderIsPage ? "\"websocket\""
                       : "\"udp\"")
    << ", \"seconds\": " << seconds
    << ", \"datagrams_per_s\": " << (seconds > 0 ? static_cast<double>(datagrams) / seconds : 0.0)
    << ", \"frames_per_s\": " << (seconds > 0 ? static_cast<double>(framesComplete) / seconds : 0.0)
    << ", \"thread_cpu_s\": " << threadCpu_s << ", \"socket_buffer_bytes\": " << socketBufferBytes
    << ", \"web\": " << (web ? web->json() : "null") << "}";
  return o.str();
}

std::vector<std::string> ReceiverStats::lines() const {
  using std::to_string;
  std::vector<std::string> out;
  out.push_back(sender.empty() ? "waiting for a sender"
                               : "sender " + senderName + " at " + sender +
                                     (senderIsPage ? " (web page, WebSocket)" : " (UDP)"));
  if (web) {
    out.push_back("web: " + to_string(web->websocketsOpen) + " page" +
                  (web->websocketsOpen == 1 ? "" : "s") + " connected, " +
                  to_string(web->upgradesRefused + web->connectionsRefused + web->messagesRefused) +
                  " refused" +
                  (web->lastRefusal.empty() ? "" : " (last: " + web->lastRefusal + ")"));
  }
  out.push_back(to_string(framesComplete) + " frames complete, " +
                to_string(framesDroppedTotal()) + " dropped, " + to_string(framesUnseen) +
                " unseen, " + to_string(framesQueueDropped) + " dropped by the queue");
  out.push_back(to_string(datagrams) + " datagrams, " + to_string(rejectedTotal()) +
                " refused, " + to_string(otherSession) + " other session");
  out.push_back("gyro: " + (hasGyro ? to_string(gyroReadings) + " readings, " +
                                          to_string(gyroLost) + " lost"
                                    : std::string("none")));
  auto counted = [](std::uint64_t n, const std::string& one) {
    return to_string(n) + " " + one + (n == 1 ? "" : "s");
  };
  out.push_back("answers: " + counted(nacksSent, "nack") + " for " +
                counted(fragmentsAsked, "fragment") + " and " + counted(framesAsked, "whole frame"));
  if (parityShards + parityUnneeded > 0) {
    out.push_back("parity: " + counted(parityShards + parityUnneeded, "shard") + ", " +
                  counted(fragmentsRebuilt, "fragment") + " rebuilt");
  }
  if (reportsSent > 0) {
    out.push_back("link: " + fixed(100 * linkLoss, 1) + "% lost, " + fixed(linkDelay_ms, 1) +
                  " ms queueing; " + fixed(linkFrameRate_hz, 1) +
                  (nominalFrameRate_hz > 0 ? " of " + fixed(nominalFrameRate_hz, 0) : "") +
                  " frames/s, " + fixed(linkFrameBytes / 1000, 1) + " kB each");
  }
  if (acksSent > 0 || unbound > 0) {
    out.push_back("keyed: " + counted(acksSent, "hello") + " acknowledged, " +
                  counted(unbound, "unbound datagram") + " refused");
  }
  return out;
}

}  // namespace microsnap::net
