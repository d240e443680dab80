// The key file: a small regular file, one trailing newline dropped; anything else is named.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "net/protocol.h"
#include "test_errors.h"

namespace microsnap::net {
namespace {

using Bytes = std::vector<std::uint8_t>;

class KeyFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("microsnap_key_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
            "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& content) {
    const auto path = dir_ / name;
    std::ofstream(path, std::ios::binary) << content;
    return path.string();
  }
  std::filesystem::path dir_;
};

std::string messageOf(const std::string& path) {
  return test::messageOf<std::runtime_error>([&] { loadKeyFile(path); });
}

TEST_F(KeyFile, MissingFileIsNamed) {
  const std::string path = (dir_ / "no-such.key").string();
  const std::string message = messageOf(path);
  EXPECT_NE(message.find(path), std::string::npos) << message;
}

TEST_F(KeyFile, ShortKeyIsNamedWithItsLength) {
  const std::string path = write("short.key", std::string(15, 'k') + "\n");
  const std::string message = messageOf(path);
  EXPECT_NE(message.find(path), std::string::npos) << message;
  EXPECT_NE(message.find("15"), std::string::npos) << message;
  EXPECT_NE(messageOf(write("empty.key", "")).find("empty.key"), std::string::npos);
}

TEST_F(KeyFile, OneTrailingNewlineIsNotPartOfTheKey) {
  const std::string secret = "0123456789abcdef";
  EXPECT_EQ(loadKeyFile(write("lf.key", secret + "\n")).bytes, Bytes(secret.begin(), secret.end()));
  EXPECT_EQ(loadKeyFile(write("crlf.key", secret + "\r\n")).bytes,
            Bytes(secret.begin(), secret.end()));
  std::string binary(20, '\0');
  binary[3] = '\n';
  binary[19] = '\xFF';
  EXPECT_EQ(loadKeyFile(write("binary.key", binary)).bytes, Bytes(binary.begin(), binary.end()));
}

// What a key file must be (issue 11, item 15): a small regular file.  Anything
// else is refused at once with the file named, never read without end (a
// device), blocked on (a FIFO without a writer) or slurped whole (100 MB).
std::string keyFileMessage(const std::string& path) {
  const std::string message = messageOf(path);
  EXPECT_NE(message.find(path), std::string::npos) << message;
  return message;
}

TEST_F(KeyFile, ADirectoryIsNamed) {
  const std::string path = (dir_ / "keys").string();
  std::filesystem::create_directories(path);
  EXPECT_NE(keyFileMessage(path).find("directory"), std::string::npos);
}

TEST_F(KeyFile, ADeviceIsNotAKeyFile) {
  EXPECT_NE(keyFileMessage("/dev/zero").find("not a regular file"), std::string::npos);
  EXPECT_NE(keyFileMessage("/dev/null").find("not a regular file"), std::string::npos);
}

TEST_F(KeyFile, AFifoIsRefusedWithoutWaitingForAWriter) {
  const std::string path = (dir_ / "key.fifo").string();
  ASSERT_EQ(mkfifo(path.c_str(), 0600), 0);
  EXPECT_NE(keyFileMessage(path).find("not a regular file"), std::string::npos);
}

TEST_F(KeyFile, AHundredMegabyteFileIsTooLarge) {
  const std::string path = write("big.key", "");
  std::filesystem::resize_file(path, 100'000'000);  // sparse: costs no disk
  const std::string message = keyFileMessage(path);
  EXPECT_NE(message.find("100000000 bytes"), std::string::npos) << message;
  EXPECT_NE(message.find("4096"), std::string::npos) << message;
  const std::string largest = write("largest.key", std::string(kMaxKeyFileBytes, 'k'));
  EXPECT_EQ(loadKeyFile(largest).bytes.size(), kMaxKeyFileBytes);
}

}  // namespace
}  // namespace microsnap::net
