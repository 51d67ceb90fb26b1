// config::ConfigBuilder: YAML text, then `--set` lines. The input is split at the first line
// "---8<---": before it YAML, after it one override per line.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "anacal/config/config_builder.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace anacal;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  constexpr std::string_view kSplit = "\n---8<---\n";
  const auto split = text.find(kSplit);
  const std::string_view yaml = text.substr(0, split);
  const std::string_view overrides = split == std::string_view::npos ? std::string_view() : text.substr(split + kSplit.size());
  fuzz::expect_only_core_errors([&] {
    config::ConfigBuilder builder;
    builder.add_yaml_text(yaml, "fuzz.yaml");
    std::size_t start = 0;
    while (start < overrides.size()) {
      const auto end = overrides.find('\n', start);
      builder.add_override(overrides.substr(start, end == std::string_view::npos ? std::string_view::npos : end - start));
      if (end == std::string_view::npos) break;
      start = end + 1;
    }
    const config::Settings s = builder.build();
    (void)config::dump_yaml(s, true);
    (void)config::settings_sha256(s);
  });
  return 0;
}
