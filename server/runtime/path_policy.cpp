#include "path_policy.h"

#include "anacal/core/error.h"

namespace anacal::server {
namespace fs = std::filesystem;
using core::ErrorCode;

PathPolicy::PathPolicy(const std::vector<fs::path>& roots) {
  for (const auto& r : roots) {
    std::error_code ec;
    const fs::path c = fs::canonical(r, ec);
    if (ec || !fs::is_directory(c))
      core::fail(ErrorCode::kInvalidArgument, "allowed root " + r.string() + ": not an existing directory");
    roots_.push_back(c);
  }
}

bool PathPolicy::under_root(const fs::path& canonical) const {
  for (const auto& root : roots_) {
    auto r = root.begin();
    auto p = canonical.begin();
    for (; r != root.end() && p != canonical.end() && *r == *p; ++r, ++p) {
    }
    if (r == root.end()) return true;
  }
  return false;
}

namespace {
[[noreturn]] void denied(const std::string& path, const std::string& why) {
  core::fail(ErrorCode::kPermissionDenied, "server path " + path + ": " + why);
}
}  // namespace

fs::path PathPolicy::input(const std::string& path) const {
  if (roots_.empty()) denied(path, "this server allows no server-side paths (no --allowed-root)");
  if (path.empty() || fs::path(path).is_relative()) denied(path, "must be an absolute path");
  // Check the lexical form first, so a missing file outside the roots is refused, not "not found".
  const fs::path lexical = fs::weakly_canonical(fs::path(path));
  if (!under_root(lexical)) denied(path, "outside the allowed roots");
  std::error_code ec;
  const fs::path c = fs::canonical(path, ec);
  if (ec) core::fail(ErrorCode::kNotFound, "server path " + path + ": no such file");
  if (!under_root(c)) denied(path, "resolves outside the allowed roots");
  if (!fs::is_regular_file(c)) core::fail(ErrorCode::kInvalidArgument, "server path " + path + ": not a regular file");
  return c;
}

fs::path PathPolicy::output(const std::string& path) const {
  if (roots_.empty()) denied(path, "this server allows no server-side paths (no --allowed-root)");
  if (path.empty() || fs::path(path).is_relative()) denied(path, "must be an absolute path");
  const fs::path p(path);
  if (!p.has_filename()) core::fail(ErrorCode::kInvalidArgument, "server path " + path + ": names a directory, not a file");
  const fs::path parent = output_directory(p.parent_path().string());
  const fs::path full = parent / p.filename();
  std::error_code ec;
  if (fs::is_symlink(full, ec)) {
    const fs::path target = fs::weakly_canonical(full);
    if (!under_root(target)) denied(path, "is a symlink out of the allowed roots");
  }
  return full;
}

fs::path PathPolicy::output_directory(const std::string& path) const {
  if (roots_.empty()) denied(path, "this server allows no server-side paths (no --allowed-root)");
  if (path.empty() || fs::path(path).is_relative()) denied(path, "must be an absolute path");
  if (!under_root(fs::weakly_canonical(fs::path(path)))) denied(path, "outside the allowed roots");
  std::error_code ec;
  const fs::path c = fs::canonical(path, ec);
  if (ec || !fs::is_directory(c)) core::fail(ErrorCode::kNotFound, "server path " + path + ": no such directory");
  if (!under_root(c)) denied(path, "resolves outside the allowed roots");
  return c;
}

}  // namespace anacal::server
