// compasscal: strict reading of YAML mappings (unknown keys, wrong types and
// impossible values become errors naming the file and the key).
#pragma once

#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

#include "compasscal/core/printable_text.h"

namespace YAML {
class Node;
}

namespace compasscal {

/// A configuration error; what() names the file and the key.
class ConfigError : public std::runtime_error {
 public:
  /// The message as displayText makes it: a config's keys and paths are the
  /// user's text, any bytes at all.
  explicit ConfigError(const std::string& message) : std::runtime_error(displayText(message)) {}
};

/// A view of one YAML mapping with its dotted path ("model.grid") for errors.
/// Every key read is remembered; finish() rejects the keys nobody read.
class YamlMap {
 public:
  YamlMap(const YAML::Node& node, std::string file, std::string path);
  ~YamlMap();
  YamlMap(const YamlMap&) = delete;
  YamlMap& operator=(const YamlMap&) = delete;

  /// Whether key is given; a key given a YAML null (~, null, nothing after
  /// the colon) is refused (ConfigError naming it), not taken as absent.
  bool has(const std::string& key) const;
  double number(const std::string& key, double fallback) const;
  double requiredNumber(const std::string& key) const;
  int integer(const std::string& key, int fallback) const;
  bool boolean(const std::string& key, bool fallback) const;
  std::string text(const std::string& key, const std::string& fallback) const;
  std::string requiredText(const std::string& key) const;
  /// A list of numbers of the given length (any length when n < 0).
  std::vector<double> numbers(const std::string& key, int n,
                              const std::vector<double>& fallback) const;
  std::vector<std::string> texts(const std::string& key,
                                 const std::vector<std::string>& fallback) const;
  /// A nested mapping (empty mapping when absent).
  YamlMap map(const std::string& key) const;
  /// A list of mappings.
  std::vector<const YAML::Node*> list(const std::string& key) const;
  /// The raw node (for keys with several possible shapes).
  const YAML::Node& node(const std::string& key) const;
  /// Is the value of key a scalar (not a map or list)?
  bool isScalar(const std::string& key) const;
  /// Throw ConfigError for any key not read (lists allowed keys).
  void finish() const;

  /// Error for a key: "FILE: key 'path.key': msg".
  [[noreturn]] void fail(const std::string& key, const std::string& msg) const;
  const std::string& file() const { return file_; }
  std::string dotted(const std::string& key) const;

 private:
  struct Impl;
  Impl* impl_;
  std::string file_, path_;
};

/// The largest YAML config read, bytes (16 MiB; a config is a few kB, a
/// list of 100 000 stations under 1 MB).
constexpr std::size_t kMaxYamlFileBytes = std::size_t{16} << 20;

/// Load a YAML file (a regular file, or a pipe read no further than
/// kMaxYamlFileBytes); ConfigError naming the file on a missing or larger
/// file or a syntax error (with line and column).
YAML::Node loadYamlFile(const std::string& path);
/// Parse YAML text (for tests and in-memory configs).
YAML::Node loadYamlText(const std::string& text, const std::string& name);

/// Folder of a file path ("." when none); path joined to a base folder unless
/// it is absolute.
std::string folderOf(const std::string& path);
std::string resolvePath(const std::string& base_folder, const std::string& path);

}  // namespace compasscal
