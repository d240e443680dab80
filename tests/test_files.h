// What the file-reading tests share: a scratch folder, files written whole,
// and a look through a reader's problems for the one naming a file and line.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace microsnap::test {

// A fresh folder under the system's temporary directory, named after the
// test, removed with everything in it.
class TempDir {
 public:
  TempDir() {
    static int counter = 0;
    const std::string test = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    path_ = std::filesystem::temp_directory_path() /
            ("microsnap_test_" + std::to_string(::getpid()) + "_" + std::to_string(++counter) +
             "_" + test);
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

inline void writeText(const std::filesystem::path& path, const std::string& text) {
  std::filesystem::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary) << text;
}

// True when some problem names `path:line` (then ':' or a range "..") and contains `fragment`.
inline bool reported(const std::vector<std::string>& problems, const std::string& path, int line,
                     const std::string& fragment) {
  const std::string where = path + ":" + std::to_string(line);
  for (const std::string& p : problems) {
    if (p.starts_with(where + ":") || p.starts_with(where + "..")) {
      if (p.find(fragment) != std::string::npos) return true;
    }
  }
  return false;
}

inline std::string joined(const std::vector<std::string>& lines) {
  std::string out;
  for (const std::string& l : lines) out += l + "\n";
  return out;
}

}  // namespace microsnap::test
