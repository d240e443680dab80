// The message of the error a call throws: what the tests of refusals read.
#pragma once

#include <string>
#include <utility>

namespace microsnap::test {

// What `call()` throws as an `Error`, or "" when it returns. An exception of
// another type goes on to the test, which fails: the type is part of the refusal.
template <typename Error, typename Call>
std::string messageOf(Call&& call) {
  try {
    std::forward<Call>(call)();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace microsnap::test
