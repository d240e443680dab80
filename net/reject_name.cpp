#include "net/protocol.h"

namespace microsnap::net {

const char* rejectName(Reject r) {
  switch (r) {
    case Reject::Truncated:
      return "truncated";
    case Reject::Oversize:
      return "oversize";
    case Reject::BadMagic:
      return "bad_magic";
    case Reject::BadVersion:
      return "bad_version";
    case Reject::BadType:
      return "bad_type";
    case Reject::BadChecksum:
      return "bad_checksum";
    case Reject::Unauthenticated:
      return "unauthenticated";
    case Reject::BadTag:
      return "bad_tag";
    case Reject::Malformed:
      return "malformed";
    case Reject::kCount:
      break;
  }
  return "?";
}

}  // namespace microsnap::net
