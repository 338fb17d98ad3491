// A fresh folder under the system temp dir ($TMPDIR, default /tmp) for a test's files (SQLite
// databases, recordings, server data dirs), removed with everything in it at destruction.
#pragma once

#include <filesystem>
#include <string>

namespace pdr::test {

class TempDir {
 public:
  /// Creates `<temp dir>/<prefix>-XXXXXX`; throws std::runtime_error when mkdtemp fails.
  explicit TempDir(const std::string& prefix = "pdr-test");
  /// Gives the owner write access back first: a test may have made the folder read-only.
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

}  // namespace pdr::test
