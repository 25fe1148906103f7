#include "pldm/common/config.h"

#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <sstream>

namespace pldm
{
namespace
{
std::string describe(const YAML::Node& n)
{
  std::stringstream ss;
  ss << n;
  return ss.str();
}

void collectUnknown(const YAML::Node& node, const std::string& prefix, const std::set<std::string>& read,
                    std::vector<std::string>& unknown)
{
  if (!node.IsMap())
    return;
  for (const auto& kv : node)
  {
    // A complex key (`? [a, b]: x`, `? {a: b}: x`) is never one a getter reads: report it, do not fail to convert it.
    const std::string key = kv.first.IsScalar() ? kv.first.Scalar() : describe(kv.first);
    const std::string full = prefix.empty() ? key : prefix + "." + key;
    if (read.count(full) == 0)
      unknown.push_back(full);
    else if (kv.second.IsMap())
      collectUnknown(kv.second, full, read, unknown);
    else if (kv.second.IsSequence())
      for (size_t i = 0; i < kv.second.size(); ++i)
        collectUnknown(kv.second[i], fmt::format("{}[{}]", full, i), read, unknown);
  }
}
}  // namespace

ConfigNode::ConfigNode(std::shared_ptr<State> state, YAML::Node node, std::string prefix)
  : state_(std::move(state)), node_(std::move(node)), prefix_(std::move(prefix))
{
}

ConfigNode ConfigNode::loadFile(const std::string& path)
{
  std::ifstream in(path);
  if (!in)
    throw ConfigError(fmt::format("{}: cannot open config file", path));
  std::stringstream ss;
  ss << in.rdbuf();
  return loadString(ss.str(), path);
}

ConfigNode ConfigNode::loadString(const std::string& text, const std::string& source)
{
  auto state = std::make_shared<State>();
  state->source = source;
  try
  {
    state->root = YAML::Load(text);
  }
  catch (const YAML::Exception& e)
  {
    throw ConfigError(fmt::format("{}: YAML syntax error: {}", source, e.what()));
  }
  if (state->root.IsNull())
    state->root = YAML::Node(YAML::NodeType::Map);
  if (!state->root.IsMap())
    throw ConfigError(fmt::format("{}: the top level must be a mapping of keys to values", source));
  YAML::Node root = state->root;
  return ConfigNode(state, root, "");
}

ConfigNode ConfigNode::empty(const std::string& source)
{
  return loadString("{}", source);
}

std::string ConfigNode::path(const std::string& key) const
{
  return prefix_.empty() ? key : prefix_ + "." + key;
}

void ConfigNode::fail(const std::string& key, const std::string& what) const
{
  throw ConfigError(fmt::format("{}: {} {}", state_->source, path(key), what));
}

YAML::Node ConfigNode::lookup(const std::string& key) const
{
  if (!node_ || !node_.IsMap())
    return YAML::Node();
  // const access so that a missing key does not get inserted
  const YAML::Node& cn = node_;
  YAML::Node v = cn[key];
  if (v)
    state_->read.insert(path(key));
  return v;
}

bool ConfigNode::has(const std::string& key) const
{
  if (!node_ || !node_.IsMap())
    return false;
  const YAML::Node& cn = node_;
  return static_cast<bool>(cn[key]);
}

ConfigNode ConfigNode::child(const std::string& key) const
{
  YAML::Node v = lookup(key);
  if (!v || v.IsNull())
    return ConfigNode(state_, YAML::Node(YAML::NodeType::Map), path(key));
  if (!v.IsMap())
    fail(key, fmt::format("must be a mapping, got `{}`", describe(v)));
  return ConfigNode(state_, v, path(key));
}

std::vector<ConfigNode> ConfigNode::children(const std::string& key) const
{
  YAML::Node v = lookup(key);
  std::vector<ConfigNode> out;
  if (!v || v.IsNull())
    return out;
  if (!v.IsSequence())
    fail(key, fmt::format("must be a list of mappings, got `{}`", describe(v)));
  for (size_t i = 0; i < v.size(); ++i)
  {
    const std::string name = fmt::format("{}[{}]", key, i);
    if (!v[i].IsMap())
      fail(name, fmt::format("must be a mapping, got `{}`", describe(v[i])));
    out.push_back(ConfigNode(state_, v[i], path(name)));
  }
  return out;
}

double ConfigNode::getDouble(const std::string& key, double def, double lo, double hi) const
{
  YAML::Node v = lookup(key);
  double x = def;
  if (v && !v.IsNull())
  {
    if (!v.IsScalar())
      fail(key, fmt::format("must be a number, got `{}`", describe(v)));
    try
    {
      x = v.as<double>();
    }
    catch (const YAML::Exception&)
    {
      fail(key, fmt::format("must be a number, got `{}`", v.Scalar()));
    }
  }
  if (!std::isfinite(x))
    fail(key, fmt::format("= {} is not a finite number", x));
  if (x < lo || x > hi)
    fail(key, fmt::format("= {} is out of range [{}, {}]", x, lo, hi));
  return x;
}

int64_t ConfigNode::getInt(const std::string& key, int64_t def, int64_t lo, int64_t hi) const
{
  YAML::Node v = lookup(key);
  int64_t x = def;
  if (v && !v.IsNull())
  {
    if (!v.IsScalar())
      fail(key, fmt::format("must be an integer, got `{}`", describe(v)));
    try
    {
      x = v.as<int64_t>();
    }
    catch (const YAML::Exception&)
    {
      // Accept integral floats written in scientific notation, e.g. 3.0e6.
      double d = 0.0;
      try
      {
        d = v.as<double>();
      }
      catch (const YAML::Exception&)
      {
        fail(key, fmt::format("must be an integer, got `{}`", v.Scalar()));
      }
      if (!std::isfinite(d) || std::floor(d) != d || std::fabs(d) > 9.0e15)
        fail(key, fmt::format("must be an integer, got `{}`", v.Scalar()));
      x = static_cast<int64_t>(d);
    }
  }
  if (x < lo || x > hi)
    fail(key, fmt::format("= {} is out of range [{}, {}]", x, lo, hi));
  return x;
}

bool ConfigNode::getBool(const std::string& key, bool def) const
{
  YAML::Node v = lookup(key);
  if (!v || v.IsNull())
    return def;
  try
  {
    return v.as<bool>();
  }
  catch (const YAML::Exception&)
  {
    fail(key, fmt::format("must be true or false, got `{}`", describe(v)));
  }
}

std::string ConfigNode::getString(const std::string& key, const std::string& def) const
{
  YAML::Node v = lookup(key);
  if (!v || v.IsNull())
    return def;
  if (!v.IsScalar())
    fail(key, fmt::format("must be a string, got `{}`", describe(v)));
  return v.Scalar();
}

std::string ConfigNode::getEnum(const std::string& key, const std::string& def,
                                const std::vector<std::string>& allowed) const
{
  std::string s = getString(key, def);
  for (const auto& a : allowed)
    if (a == s)
      return s;
  fail(key, fmt::format("= `{}` is not one of: {}", s, fmt::join(allowed, ", ")));
}

std::optional<double> ConfigNode::getOptionalDouble(const std::string& key, double lo, double hi) const
{
  YAML::Node v = lookup(key);
  if (!v || v.IsNull())
    return std::nullopt;
  return getDouble(key, 0.0, lo, hi);
}

void ConfigNode::checkNoUnknownKeys() const
{
  std::vector<std::string> unknown;
  collectUnknown(state_->root, "", state_->read, unknown);
  if (!unknown.empty())
    throw ConfigError(fmt::format("{}: unknown config key(s): {} (check the spelling; see the config files' comments and docs/)",
                                  state_->source, fmt::join(unknown, ", ")));
}

}  // namespace pldm
