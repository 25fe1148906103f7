#pragma once
/// @file params.h
/// Declare-once settings (after nav2's ParametersHandler): every knob of a settings struct is one row of its
/// ParamTable, with its name, default, range and doc. The YAML reader, the JSON writer, the range check, the ROS
/// parameters and the dynamic_reconfigure description all follow that row, so a knob cannot have two names, two
/// defaults or two ranges. A struct built from a table takes its defaults from it (`Params::defaults()`).

#include "pldm/common/config.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <variant>
#include <vector>

namespace pldm
{
/// A knob's value, whatever its type.
using ParamValue = std::variant<int64_t, double, bool, std::string>;

enum class ParamKind
{
  kInt,
  kDouble,
  kBool,
  kString,  ///< an enumeration when `choices` is non-empty
};

/// One declared knob of a settings struct `S`.
template <class S>
struct Param
{
  std::string name;
  std::string doc;
  ParamKind kind = ParamKind::kInt;
  ParamValue def;
  double lo = -std::numeric_limits<double>::infinity(), hi = std::numeric_limits<double>::infinity();
  /// The exact range of an integer knob (lo and hi hold it rounded to double).
  int64_t ilo = std::numeric_limits<int64_t>::min(), ihi = std::numeric_limits<int64_t>::max();
  std::vector<std::string> choices;
  bool live = false;  ///< a running controller applies a change without rebuilding anything
  bool is_unsigned = false;  ///< an unsigned member (a seed): JSON holds it unsigned
  std::function<ParamValue(const S&)> get;
  std::function<void(S&, const ParamValue&)> set;

  /// Empty if `v` is a valid value of this knob, else why not (naming the knob).
  std::string why(const ParamValue& v) const
  {
    if (kind == ParamKind::kInt)
    {
      const int64_t x = std::get<int64_t>(v);
      if (x < ilo || x > ihi)
        return fmt::format("{} = {} is out of range [{}, {}]", name, x, ilo, ihi);
    }
    else if (kind == ParamKind::kDouble)
    {
      const double x = std::get<double>(v);
      if (!std::isfinite(x) || x < lo || x > hi)
        return fmt::format("{} = {} is out of range [{}, {}]", name, x, lo, hi);
    }
    else if (kind == ParamKind::kString && !choices.empty())
    {
      for (const auto& c : choices)
        if (c == std::get<std::string>(v))
          return "";
      return fmt::format("{} = `{}` is not one of: {}", name, std::get<std::string>(v), fmt::join(choices, ", "));
    }
    return "";
  }
};

/// The knobs of a settings struct `S`, in declaration order.
template <class S>
class Params
{
public:
  /// An integer knob (any integral member type).
  template <class T, std::enable_if_t<std::is_integral_v<T> && !std::is_same_v<T, bool>, int> = 0>
  Params& add(const std::string& name, T S::*member, int64_t def, int64_t lo, int64_t hi, const std::string& doc)
  {
    Param<S> p = base(name, doc, ParamKind::kInt, ParamValue(def));
    p.ilo = lo;
    p.ihi = hi;
    p.is_unsigned = std::is_unsigned_v<T>;
    p.lo = static_cast<double>(lo);
    p.hi = static_cast<double>(hi);
    p.get = [member](const S& s) { return ParamValue(static_cast<int64_t>(s.*member)); };
    p.set = [member](S& s, const ParamValue& v) { s.*member = static_cast<T>(std::get<int64_t>(v)); };
    return push(std::move(p));
  }
  Params& add(const std::string& name, double S::*member, double def, double lo, double hi, const std::string& doc)
  {
    Param<S> p = base(name, doc, ParamKind::kDouble, ParamValue(def));
    p.lo = lo;
    p.hi = hi;
    p.get = [member](const S& s) { return ParamValue(s.*member); };
    p.set = [member](S& s, const ParamValue& v) { s.*member = std::get<double>(v); };
    return push(std::move(p));
  }
  Params& add(const std::string& name, bool S::*member, bool def, const std::string& doc)
  {
    Param<S> p = base(name, doc, ParamKind::kBool, ParamValue(def));
    p.get = [member](const S& s) { return ParamValue(s.*member); };
    p.set = [member](S& s, const ParamValue& v) { s.*member = std::get<bool>(v); };
    return push(std::move(p));
  }
  /// A string knob; with `choices`, one of them.
  Params& add(const std::string& name, std::string S::*member, const std::string& def,
              const std::vector<std::string>& choices, const std::string& doc)
  {
    Param<S> p = base(name, doc, ParamKind::kString, ParamValue(def));
    p.choices = choices;
    p.get = [member](const S& s) { return ParamValue(s.*member); };
    p.set = [member](S& s, const ParamValue& v) { s.*member = std::get<std::string>(v); };
    return push(std::move(p));
  }
  /// Marks the knob added last as live (a running controller applies it without a rebuild).
  Params& live()
  {
    params_.back().live = true;
    return *this;
  }
  /// Takes knob `name` of a nested settings struct (S::*member of type T) under the same name, doc and range;
  /// `def`, when given, replaces its default (a consumer whose use differs, such as a controller's fixed horizon).
  template <class T>
  Params& nest(T S::*member, const Params<T>& inner, const std::string& name, std::optional<ParamValue> def = {})
  {
    const Param<T>& q = inner.at(name);
    Param<S> p;
    p.name = q.name;
    p.doc = q.doc;
    p.kind = q.kind;
    p.def = def ? *def : q.def;
    p.lo = q.lo;
    p.hi = q.hi;
    p.ilo = q.ilo;
    p.ihi = q.ihi;
    p.choices = q.choices;
    p.live = q.live;
    p.get = [member, g = q.get](const S& s) { return g(s.*member); };
    p.set = [member, st = q.set](S& s, const ParamValue& v) { st(s.*member, v); };
    if (const auto why = p.why(p.def); !why.empty())
      throw std::logic_error("Params::nest: default " + why);
    return push(std::move(p));
  }

  const std::vector<Param<S>>& all() const { return params_; }
  const Param<S>* find(const std::string& name) const
  {
    for (const auto& p : params_)
      if (p.name == name)
        return &p;
    return nullptr;
  }
  const Param<S>& at(const std::string& name) const
  {
    if (const auto* p = find(name))
      return *p;
    throw std::logic_error("Params: no knob named " + name);
  }

  /// Sets every declared knob of `s` to its default.
  void defaults(S& s) const
  {
    for (const auto& p : params_)
      p.set(s, p.def);
  }
  /// Reads every declared knob present in `node` into `s` (absent ones keep their value), each validated against
  /// its row; a bad value throws ConfigError naming the file and the key.
  void read(const ConfigNode& node, S& s) const
  {
    for (const auto& p : params_)
    {
      const ParamValue cur = p.get(s);
      switch (p.kind)
      {
        case ParamKind::kInt:
          p.set(s, ParamValue(node.getInt(p.name, std::get<int64_t>(cur), p.ilo, p.ihi)));
          break;
        case ParamKind::kDouble:
          p.set(s, ParamValue(node.getDouble(p.name, std::get<double>(cur), p.lo, p.hi)));
          break;
        case ParamKind::kBool:
          p.set(s, ParamValue(node.getBool(p.name, std::get<bool>(cur))));
          break;
        case ParamKind::kString:
          p.set(s, ParamValue(p.choices.empty() ? node.getString(p.name, std::get<std::string>(cur))
                                                : node.getEnum(p.name, std::get<std::string>(cur), p.choices)));
          break;
      }
    }
  }
  /// Reads every declared knob present in the JSON object `j` into `s` (absent ones keep their value), each
  /// validated against its row; a bad value throws ConfigError naming `source` and the key. Unknown keys are left
  /// to the caller (metadata may hold more).
  void readJson(const nlohmann::json& j, S& s, const std::string& source) const
  {
    for (const auto& p : params_)
    {
      if (!j.contains(p.name))
        continue;
      const auto& x = j.at(p.name);
      ParamValue v;
      if (p.kind == ParamKind::kInt && x.is_number_integer())
        v = x.template get<int64_t>();
      else if (p.kind == ParamKind::kDouble && x.is_number())
        v = x.template get<double>();
      else if (p.kind == ParamKind::kBool && x.is_boolean())
        v = x.template get<bool>();
      else if (p.kind == ParamKind::kString && x.is_string())
        v = x.template get<std::string>();
      else
        throw ConfigError(fmt::format("{}: {} = {} has the wrong type", source, p.name, x.dump()));
      if (auto why = p.why(v); !why.empty())
        throw ConfigError(fmt::format("{}: {}", source, why));
      p.set(s, v);
    }
  }
  /// A struct of the defaults, with the knobs `node` sets read as read() does.
  S make(const ConfigNode& node) const
  {
    S s;
    defaults(s);
    read(node, s);
    return s;
  }
  /// A struct of the defaults, with the knobs the JSON object `j` holds read as readJson() does.
  S makeJson(const nlohmann::json& j, const std::string& source) const
  {
    S s;
    defaults(s);
    readJson(j, s, source);
    return s;
  }
  /// Every knob of `s`, by name.
  nlohmann::json toJson(const S& s) const
  {
    nlohmann::json j = nlohmann::json::object();
    for (const auto& p : params_)
    {
      const ParamValue v = p.get(s);
      if (p.is_unsigned)
        j[p.name] = static_cast<uint64_t>(std::get<int64_t>(v));
      else
        std::visit([&](const auto& x) { j[p.name] = x; }, v);
    }
    return j;
  }
  /// Empty if every knob of `s` is in its range, else the first that is not, by name.
  std::string check(const S& s) const
  {
    for (const auto& p : params_)
      if (auto why = p.why(p.get(s)); !why.empty())
        return why;
    return "";
  }
  /// Sets knob `name` of `s` to `v` after validating it; throws std::invalid_argument naming the knob.
  void set(S& s, const std::string& name, const ParamValue& v) const
  {
    const auto& p = at(name);
    if (v.index() != p.def.index())
      throw std::invalid_argument(fmt::format("{}: wrong value type", name));
    if (auto why = p.why(v); !why.empty())
      throw std::invalid_argument(why);
    p.set(s, v);
  }

private:
  static Param<S> base(const std::string& name, const std::string& doc, ParamKind kind, ParamValue def)
  {
    Param<S> p;
    p.name = name;
    p.doc = doc;
    p.kind = kind;
    p.def = std::move(def);
    return p;
  }
  Params& push(Param<S> p)
  {
    if (find(p.name))
      throw std::logic_error("Params: knob declared twice: " + p.name);
    if (auto why = p.why(p.def); !why.empty())
      throw std::logic_error("Params: default " + why);
    params_.push_back(std::move(p));
    return *this;
  }

  std::vector<Param<S>> params_;
};

}  // namespace pldm
