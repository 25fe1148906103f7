#pragma once
/// @file registry.h
/// A registry of named entries (environments, methods): registered once at start-up, then looked up by the name a
/// config or a checkpoint records. Register before any thread looks entries up.

#include <fmt/format.h>

#include <stdexcept>
#include <string>
#include <vector>

namespace pldm
{
/// `Entry` has a `std::string name`.
template <class Entry>
class Registry
{
public:
  /// `kind` names the entries in errors ("environment", "method").
  explicit Registry(std::string kind) : kind_(std::move(kind)) {}

  /// Adds `entry`; replaces an entry of the same name (so that registration functions are idempotent).
  void add(Entry entry)
  {
    if (entry.name.empty())
      throw std::invalid_argument("Registry::add: a " + kind_ + " without a name");
    for (auto& e : entries_)
      if (e.name == entry.name)
      {
        e = std::move(entry);
        return;
      }
    entries_.push_back(std::move(entry));
  }

  /// Null if `name` is not registered.
  const Entry* find(const std::string& name) const
  {
    for (const auto& e : entries_)
      if (e.name == name)
        return &e;
    return nullptr;
  }

  /// Throws std::invalid_argument naming `name` and the registered entries.
  const Entry& at(const std::string& name) const
  {
    if (const Entry* e = find(name))
      return *e;
    throw std::invalid_argument(fmt::format("{} `{}` is not registered (registered: {})", kind_, name, listing()));
  }

  std::vector<std::string> names() const
  {
    std::vector<std::string> out;
    for (const auto& e : entries_)
      out.push_back(e.name);
    return out;
  }

  /// "a, b, c", or "none; call pldm::registerBuiltins() first".
  std::string listing() const
  {
    if (entries_.empty())
      return "none; call pldm::registerBuiltins() first";
    std::string out;
    for (const auto& e : entries_)
      out += (out.empty() ? "" : ", ") + e.name;
    return out;
  }

private:
  std::string kind_;
  std::vector<Entry> entries_;
};

}  // namespace pldm
