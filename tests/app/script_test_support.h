// What the script parser's tests share: the path mistakes are named by, and a minimal script.
#pragma once

namespace microsnap::app::script_test_support {

inline constexpr const char* kPath = "scripts/test.msnap";
// The two lines every script needs; mistakes below are written from line 3 on.
inline constexpr const char* kMinimal = "panorama pano.jpg\nhold 10\n";

}  // namespace microsnap::app::script_test_support
