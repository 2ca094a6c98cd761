// libFuzzer target: the config loader, YAML text and --set overrides
// (engine/config/config.h parse_config). The input is the YAML text up to the
// first line that is exactly `#--set`; every line after it is one override
// (`key.sub=value`), as the command line's --set passes them. Relative paths
// resolve against the repository's configs/ folder (SCALES_SOURCE_DIR), so the
// shipped configs' meshes and proxies exist; the loader only checks that
// files exist, it reads none. The documented errors (ConfigError,
// MissingFile: every scales::Error) are expected; anything else is a finding.
#include "engine/config/config.h"
#include "engine/core/errors.h"

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  static constexpr std::string_view kSeparator = "\n#--set\n";
  std::string yaml;
  std::vector<std::string> overrides;
  const std::size_t cut = input.find(kSeparator);
  if (cut == std::string_view::npos) {
    yaml = input;
  } else {
    yaml = input.substr(0, cut + 1);
    std::string_view rest = input.substr(cut + kSeparator.size());
    while (!rest.empty()) {
      const std::size_t eol = rest.find('\n');
      overrides.emplace_back(rest.substr(0, eol));
      rest = eol == std::string_view::npos ? std::string_view() : rest.substr(eol + 1);
    }
  }
  try {
    const scales::Config config = scales::parse_config(yaml, SCALES_SOURCE_DIR "/configs", overrides, "fuzz.yaml");
    (void)config;
  } catch (const scales::Error&) {
  }
  return 0;
}
