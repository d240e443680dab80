// The reports' JSON strings: whatever bytes a sender's name or a file's path
// holds, the line stays valid JSON and says what it can of them.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "app/report/json.h"

namespace microsnap::app {
namespace {

TEST(JsonString, QuotesControlsAndHostileBytesStayValidJson) {
  const std::string text = std::string("say \"hi\"\\ \n\t\x01 caf\xc3\xa9 ") + "\xff\xfe\xc3";
  const std::string literal = jsonString(text);
  const nlohmann::json parsed = nlohmann::json::parse(literal);  // throws on invalid JSON
  ASSERT_TRUE(parsed.is_string());
  const std::string back = parsed.get<std::string>();
  EXPECT_EQ(back.substr(0, 17), text.substr(0, 17)) << "quotes, backslash, controls round-trip";
  EXPECT_NE(back.find("caf\xc3\xa9"), std::string::npos) << "UTF-8 is kept";
  EXPECT_NE(back.find("\xef\xbf\xbd"), std::string::npos) << "a byte that is not UTF-8 is U+FFFD";
  EXPECT_EQ(back.find('\xff'), std::string::npos);
}

}  // namespace
}  // namespace microsnap::app
