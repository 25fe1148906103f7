#pragma once
/// @file config.h
/// Typed, bounded, documented access to YAML config files. Every value read names its full key path,
/// so a bad value fails with a message like `good.yaml: dataset.actions.good.kappa = -1 is out of range [1e-09, 1e+09]`.

#include "pldm/common/error.h"
#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace pldm
{
/// Thrown for any invalid configuration: unknown key, wrong type, out-of-range value, unreadable file.
using ConfigError = Error<struct ConfigErrorTag>;

/// A view of one YAML mapping. Reads record the keys they touch, so `checkNoUnknownKeys()` on the root
/// can reject typos (an unknown key is an error, never silently ignored).
class ConfigNode
{
public:
  /// Parses a YAML file; throws ConfigError naming the file on I/O or syntax errors.
  static ConfigNode loadFile(const std::string& path);
  /// Parses YAML text; `source` names it in error messages.
  static ConfigNode loadString(const std::string& text, const std::string& source);
  /// An empty mapping (all keys take their defaults).
  static ConfigNode empty(const std::string& source = "<defaults>");

  bool has(const std::string& key) const;
  /// A nested mapping; a missing key gives an empty mapping so that defaults apply.
  ConfigNode child(const std::string& key) const;
  /// The mappings of a list (`costs: [{type: goal}, ...]`), named `key[i]` in errors; a missing key gives none.
  std::vector<ConfigNode> children(const std::string& key) const;

  double getDouble(const std::string& key, double def, double lo = -std::numeric_limits<double>::infinity(),
                   double hi = std::numeric_limits<double>::infinity()) const;
  int64_t getInt(const std::string& key, int64_t def, int64_t lo = std::numeric_limits<int64_t>::min(),
                 int64_t hi = std::numeric_limits<int64_t>::max()) const;
  bool getBool(const std::string& key, bool def) const;
  std::string getString(const std::string& key, const std::string& def) const;
  /// A string restricted to `allowed`.
  std::string getEnum(const std::string& key, const std::string& def, const std::vector<std::string>& allowed) const;
  /// A double that may be absent or `null` (meaning "off").
  std::optional<double> getOptionalDouble(const std::string& key, double lo, double hi) const;

  /// Throws ConfigError listing every key in the document that no getter read.
  void checkNoUnknownKeys() const;

  /// Full dotted path of `key` under this node, e.g. `dataset.actions.good.kappa`.
  std::string path(const std::string& key) const;
  const std::string& source() const { return state_->source; }
  /// Formats an error message about `key` with the source and full path.
  [[noreturn]] void fail(const std::string& key, const std::string& what) const;

private:
  struct State
  {
    std::string source;
    YAML::Node root;
    std::set<std::string> read;
  };
  ConfigNode(std::shared_ptr<State> state, YAML::Node node, std::string prefix);
  YAML::Node lookup(const std::string& key) const;

  std::shared_ptr<State> state_;
  YAML::Node node_;
  std::string prefix_;
};

}  // namespace pldm
