#include "memory_budget.h"

#include <unistd.h>

#include <charconv>
#include <fstream>
#include <sstream>
#include <vector>

namespace anacal::server {
namespace {

namespace fs = std::filesystem;

// v1 writes "no limit" as the largest page-aligned int64; anything this large is no limit.
constexpr std::int64_t kNoLimitAbove = std::int64_t{1} << 62;

std::optional<std::int64_t> read_limit(const fs::path& file) {
  std::ifstream in(file);
  std::string text;
  if (!in || !(in >> text) || text == "max") return std::nullopt;
  std::int64_t v = 0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || ptr != text.data() + text.size() || v <= 0 || v >= kNoLimitAbove) return std::nullopt;
  return v;
}

// The relative cgroup path and its ancestors, deepest first: "a/b" -> "a/b", "a", "".
std::vector<fs::path> self_and_ancestors(const std::string& cgroup_path) {
  std::vector<fs::path> out;
  fs::path p = fs::path(cgroup_path).relative_path();
  while (true) {
    out.push_back(p);
    if (p.empty()) break;
    p = p.parent_path();
  }
  return out;
}

void take_lowest(std::optional<MemoryLimit>& best, const fs::path& file) {
  if (const auto v = read_limit(file); v && (!best || *v < best->bytes)) best = MemoryLimit{*v, file.string()};
}

}  // namespace

std::optional<MemoryLimit> cgroup_memory_limit(const CgroupFiles& files) {
  std::ifstream in(files.self_cgroup);
  if (!in) return std::nullopt;
  std::optional<std::string> v2_path, v1_path;
  for (std::string line; std::getline(in, line);) {
    // "hierarchy-ID:controller-list:cgroup-path"
    const auto first = line.find(':');
    const auto second = first == std::string::npos ? std::string::npos : line.find(':', first + 1);
    if (second == std::string::npos) continue;
    const std::string id = line.substr(0, first), controllers = line.substr(first + 1, second - first - 1);
    const std::string path = line.substr(second + 1);
    if (id == "0" && controllers.empty()) v2_path = path;
    std::stringstream list(controllers);
    for (std::string c; std::getline(list, c, ',');)
      if (c == "memory") v1_path = path;
  }
  std::optional<MemoryLimit> best;
  if (v1_path) {
    for (const auto& p : self_and_ancestors(*v1_path)) take_lowest(best, files.mount / "memory" / p / "memory.limit_in_bytes");
  } else if (v2_path) {
    for (const auto& p : self_and_ancestors(*v2_path)) take_lowest(best, files.mount / p / "memory.max");
  }
  return best;
}

MemoryBudget memory_budget(std::int64_t physical_bytes, const CgroupFiles& files) {
  MemoryBudget b;
  if (physical_bytes > 0) b = {physical_bytes, "physical memory"};
  if (const auto limit = cgroup_memory_limit(files); limit && (b.bytes <= 0 || limit->bytes < b.bytes))
    b = {limit->bytes, "cgroup " + limit->source};
  return b;
}

std::int64_t physical_memory_bytes() {
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGESIZE);
  return pages > 0 && page > 0 ? static_cast<std::int64_t>(pages) * page : 0;
}

}  // namespace anacal::server
