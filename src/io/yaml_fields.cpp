#include "compasscal/io/yaml_fields.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <deque>
#include <filesystem>
#include <map>
#include <set>

#include "compasscal/io/bounded_file.h"

namespace compasscal {

struct YamlMap::Impl {
  YAML::Node node;
  mutable std::set<std::string> read;
  mutable std::deque<YAML::Node> handed;  // stable addresses for node()/list()
};

YamlMap::YamlMap(const YAML::Node& node, std::string file, std::string path)
    : impl_(new Impl), file_(std::move(file)), path_(std::move(path)) {
  try {  // a refusal must not leak impl_ (the destructor does not run)
    impl_->node = node;
    if (node && !node.IsNull() && !node.IsMap())
      throw ConfigError(file_ + ": '" + (path_.empty() ? "(top)" : path_) +
                        "' must be a mapping of keys to values");
    // yaml-cpp keeps a repeated key and looks up the first: refuse it
    if (node && node.IsMap()) {
      std::map<std::string, int> line_of;
      for (const auto& kv : node) {
        const std::string k = kv.first.Scalar();
        const int line = kv.first.Mark().line + 1;
        const auto it = line_of.find(k);
        if (it != line_of.end())
          throw ConfigError(file_ + ": line " + std::to_string(line) + ": key '" + dotted(k) +
                            "' is given twice (first at line " + std::to_string(it->second) + ")");
        line_of[k] = line;
      }
    }
  } catch (...) {
    delete impl_;
    throw;
  }
}

YamlMap::~YamlMap() { delete impl_; }

std::string YamlMap::dotted(const std::string& key) const {
  return path_.empty() ? key : path_ + "." + key;
}

void YamlMap::fail(const std::string& key, const std::string& msg) const {
  throw ConfigError(file_ + ": key '" + dotted(key) + "': " + msg);
}

bool YamlMap::has(const std::string& key) const {
  impl_->read.insert(key);
  if (!impl_->node || !impl_->node.IsMap() || !impl_->node[key]) return false;
  // a key written without its value (~, null, nothing after the colon) is
  // no request for the default: refused, naming it
  if (impl_->node[key].IsNull())
    fail(key, "has no value (a YAML null: ~, null or nothing after the colon); give a value or "
              "leave the key out for the default");
  return true;
}

const YAML::Node& YamlMap::node(const std::string& key) const {
  impl_->read.insert(key);
  impl_->handed.push_back(impl_->node[key]);
  return impl_->handed.back();
}

bool YamlMap::isScalar(const std::string& key) const {
  return has(key) && impl_->node[key].IsScalar();
}

double YamlMap::number(const std::string& key, double fallback) const {
  if (!has(key)) return fallback;
  const YAML::Node n = impl_->node[key];
  if (!n.IsScalar()) fail(key, "expected a number");
  try {
    const double v = n.as<double>();
    if (!std::isfinite(v)) fail(key, "expected a finite number");
    return v;
  } catch (const YAML::Exception&) {
    fail(key, "expected a number, got '" + n.Scalar() + "'");
  }
}

double YamlMap::requiredNumber(const std::string& key) const {
  if (!has(key)) fail(key, "required number is missing");
  return number(key, 0);
}

int YamlMap::integer(const std::string& key, int fallback) const {
  if (!has(key)) return fallback;
  const YAML::Node n = impl_->node[key];
  if (!n.IsScalar()) fail(key, "expected a whole number");
  try {
    return n.as<int>();
  } catch (const YAML::Exception&) {
    fail(key, "expected a whole number, got '" + n.Scalar() + "'");
  }
}

bool YamlMap::boolean(const std::string& key, bool fallback) const {
  if (!has(key)) return fallback;
  const YAML::Node n = impl_->node[key];
  try {
    if (!n.IsScalar()) throw YAML::Exception(YAML::Mark(), "");
    return n.as<bool>();
  } catch (const YAML::Exception&) {
    fail(key, "expected true or false");
  }
}

std::string YamlMap::text(const std::string& key,
                          const std::string& fallback) const {
  if (!has(key)) return fallback;
  const YAML::Node n = impl_->node[key];
  if (!n.IsScalar()) fail(key, "expected a text value");
  return n.Scalar();
}

std::string YamlMap::requiredText(const std::string& key) const {
  if (!has(key)) fail(key, "required value is missing");
  return text(key, "");
}

std::vector<double> YamlMap::numbers(const std::string& key, int n,
                                     const std::vector<double>& fallback) const {
  if (!has(key)) return fallback;
  const YAML::Node node = impl_->node[key];
  if (!node.IsSequence())
    fail(key, n > 0 ? "expected a list of " + std::to_string(n) + " numbers"
                    : "expected a list of numbers");
  if (n >= 0 && static_cast<int>(node.size()) != n)
    fail(key, "expected " + std::to_string(n) + " numbers, got " +
                  std::to_string(node.size()));
  std::vector<double> out;
  for (const auto& e : node) {
    try {
      if (!e.IsScalar()) throw YAML::Exception(YAML::Mark(), "");
      out.push_back(e.as<double>());
    } catch (const YAML::Exception&) {
      fail(key, "expected numbers in the list");
    }
  }
  return out;
}

std::vector<std::string> YamlMap::texts(
    const std::string& key, const std::vector<std::string>& fallback) const {
  if (!has(key)) return fallback;
  const YAML::Node node = impl_->node[key];
  if (!node.IsSequence()) fail(key, "expected a list");
  std::vector<std::string> out;
  for (const auto& e : node) {
    if (!e.IsScalar()) fail(key, "expected a list of text values");
    out.push_back(e.Scalar());
  }
  return out;
}

YamlMap YamlMap::map(const std::string& key) const {
  impl_->read.insert(key);
  YAML::Node n = impl_->node && impl_->node.IsMap() ? impl_->node[key] : YAML::Node();
  if (n && !n.IsNull() && !n.IsMap()) fail(key, "expected a mapping of keys");
  return YamlMap(n, file_, dotted(key));
}

std::vector<const YAML::Node*> YamlMap::list(const std::string& key) const {
  std::vector<const YAML::Node*> out;
  if (!has(key)) return out;
  const YAML::Node n = impl_->node[key];
  if (!n.IsSequence()) fail(key, "expected a list");
  for (const auto& e : n) {
    impl_->handed.push_back(e);
  }
  // pointers into `handed` are stable only after all push_backs: take them now
  const std::size_t count = n.size();
  for (std::size_t i = impl_->handed.size() - count; i < impl_->handed.size(); ++i)
    out.push_back(&impl_->handed[i]);
  return out;
}

void YamlMap::finish() const {
  if (!impl_->node || !impl_->node.IsMap()) return;
  for (const auto& kv : impl_->node) {
    const std::string k = kv.first.Scalar();
    if (!impl_->read.count(k)) {
      std::string allowed;
      for (const auto& r : impl_->read) allowed += (allowed.empty() ? "" : ", ") + r;
      throw ConfigError(file_ + ": unknown key '" + dotted(k) + "'" +
                        (allowed.empty() ? "" : " (known here: " + allowed + ")"));
    }
  }
}

YAML::Node loadYamlFile(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw ConfigError(path + ": is a folder, not a YAML file (give the config file itself)");
  std::string text;
  try {
    text = readBoundedFile(path, kMaxYamlFileBytes, "a cruise config is a few kB");
  } catch (const BoundedReadError& e) {
    throw ConfigError(path + ": " + e.what());
  }
  try {
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(path + ": YAML error at line " + std::to_string(e.mark.line + 1) +
                      ", column " + std::to_string(e.mark.column + 1) + ": " + e.msg);
  }
}

YAML::Node loadYamlText(const std::string& text, const std::string& name) {
  try {
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(name + ": YAML error at line " + std::to_string(e.mark.line + 1) +
                      ": " + e.msg);
  }
}

std::string folderOf(const std::string& path) {
  const auto p = path.find_last_of('/');
  if (p == std::string::npos) return ".";
  if (p == 0) return "/";
  return path.substr(0, p);
}

std::string resolvePath(const std::string& base, const std::string& path) {
  if (path.empty() || path[0] == '/') return path;
  if (base.empty() || base == ".") return path;
  return std::filesystem::path(base + "/" + path).lexically_normal().string();
}

}  // namespace compasscal
