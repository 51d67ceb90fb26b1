#pragma once
// Server-side paths are allowed only below configured roots (docs/design/service.md §2.3): anything else is
// kPermissionDenied, a missing input kNotFound. Paths are resolved (symlinks, "..") before the
// check, so "root/../etc/passwd" or a symlink out of a root is refused.
#include <filesystem>
#include <string>
#include <vector>

namespace anacal::server {

class PathPolicy {
 public:
  PathPolicy() = default;
  explicit PathPolicy(const std::vector<std::filesystem::path>& roots);  // kInvalidArgument: a root that is not a directory

  // An existing file to read: canonical path, or kPermissionDenied / kNotFound naming `path`.
  std::filesystem::path input(const std::string& path) const;
  // A file to write: its parent must exist under a root (kPermissionDenied / kNotFound).
  std::filesystem::path output(const std::string& path) const;
  // A directory to write into (must exist under a root).
  std::filesystem::path output_directory(const std::string& path) const;

  bool enabled() const { return !roots_.empty(); }
  const std::vector<std::filesystem::path>& roots() const { return roots_; }

 private:
  bool under_root(const std::filesystem::path& canonical) const;
  std::vector<std::filesystem::path> roots_;  // canonical
};

}  // namespace anacal::server
