// MpcSettings::params(), the controller's one knob table: today's defaults, the planner's ranges for the nested
// knobs, bad values that name themselves, planner_config as the base the knobs override, and cfg/Controller.cfg
// (the dynamic_reconfigure description) listing exactly the table's live knobs with their type, default and range.

#include "pldm/control/mpc_controller.h"

#include "../core/test_util.h"

#include <gtest/gtest.h>

#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <stdexcept>

namespace pldm
{
namespace control
{
using namespace ::pldm::plan;
namespace
{
/// The arguments of `call(...)` split at top-level commas; string literals keep their quotes.
std::vector<std::string> splitArgs(const std::string& inner)
{
  std::vector<std::string> out(1);
  bool quoted = false;
  for (char ch : inner)
  {
    if (ch == '"')
      quoted = !quoted;
    if (ch == ',' && !quoted)
      out.emplace_back();
    else
      out.back() += ch;
  }
  for (auto& a : out)
  {
    const auto b = a.find_first_not_of(" \t"), e = a.find_last_not_of(" \t");
    a = b == std::string::npos ? "" : a.substr(b, e - b + 1);
  }
  return out;
}

std::string unquote(const std::string& s)
{
  if (s.size() < 2 || s.front() != '"' || s.back() != '"')
    throw std::invalid_argument("not a string literal: " + s);
  return s.substr(1, s.size() - 2);
}

/// The arguments of every `gen.add("name", type_t, level, "doc", default[, min, max])` line of a .cfg file, by
/// name, as written (one call per line, as cfg/Controller.cfg keeps them).
std::map<std::string, std::vector<std::string>> readCfg(const std::string& path)
{
  std::ifstream in(path);
  if (!in)
    throw std::runtime_error(path + ": cannot read");
  std::map<std::string, std::vector<std::string>> rows;
  const std::string call = "gen.add(";
  for (std::string line; std::getline(in, line);)
  {
    const auto at = line.find(call);
    if (at == std::string::npos || line.find_first_not_of(" \t") != at)
      continue;
    const auto end = line.rfind(')');
    if (end == std::string::npos || end < at + call.size())
      throw std::runtime_error(path + ": a gen.add call spans lines: " + line);
    auto args = splitArgs(line.substr(at + call.size(), end - at - call.size()));
    const std::string name = unquote(args.at(0));
    if (!rows.emplace(name, args).second)
      throw std::runtime_error(path + ": " + name + " added twice");
  }
  return rows;
}

std::string cfgType(ParamKind k)
{
  switch (k)
  {
    case ParamKind::kInt:
      return "int_t";
    case ParamKind::kDouble:
      return "double_t";
    case ParamKind::kBool:
      return "bool_t";
    case ParamKind::kString:
      return "str_t";
  }
  return "?";
}

/// The table's value `v` as a Python literal would read back: compares `text` with it.
void expectSameValue(const Param<MpcSettings>& p, const ParamValue& v, const std::string& text, const char* what)
{
  switch (p.kind)
  {
    case ParamKind::kInt:
      EXPECT_EQ(std::stoll(text), std::get<int64_t>(v)) << p.name << " " << what;
      break;
    case ParamKind::kDouble:
      EXPECT_DOUBLE_EQ(std::stod(text), std::get<double>(v)) << p.name << " " << what;
      break;
    case ParamKind::kBool:
      EXPECT_EQ(text, std::get<bool>(v) ? "True" : "False") << p.name << " " << what;
      break;
    case ParamKind::kString:
      EXPECT_EQ(unquote(text), std::get<std::string>(v)) << p.name << " " << what;
      break;
  }
}

/// What `f` throws, or "" if it does not.
template <class F>
std::string thrown(F f)
{
  try
  {
    f();
  }
  catch (const std::exception& e)
  {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(ControllerParams, ReconfigureMatchesTable)
{
  const auto cfg = readCfg(std::string(PLDM_SOURCE_DIR) + "/cfg/Controller.cfg");
  std::set<std::string> live, listed;
  for (const auto& [name, args] : cfg)
    listed.insert(name);
  for (const auto& p : MpcSettings::params().all())
  {
    if (!p.live)
      continue;
    live.insert(p.name);
    const auto it = cfg.find(p.name);
    if (it == cfg.end())
      continue;  // reported by the set comparison below
    const auto& a = it->second;
    ASSERT_GE(a.size(), 5u) << p.name;
    EXPECT_EQ(a[1], cfgType(p.kind)) << p.name;
    EXPECT_EQ(a[2], "0") << p.name << ": level";
    EXPECT_EQ(unquote(a[3]), p.doc) << p.name << ": doc";
    expectSameValue(p, p.def, a[4], "default");
    if (p.kind == ParamKind::kInt || p.kind == ParamKind::kDouble)
    {
      ASSERT_EQ(a.size(), 7u) << p.name << ": give min and max";
      EXPECT_DOUBLE_EQ(std::stod(a[5]), p.lo) << p.name << " min";
      EXPECT_DOUBLE_EQ(std::stod(a[6]), p.hi) << p.name << " max";
      if (p.kind == ParamKind::kInt)
      {
        EXPECT_LE(p.hi, std::numeric_limits<int32_t>::max()) << p.name << ": int_t is 32-bit";
      }
    }
    else
      EXPECT_EQ(a.size(), 5u) << p.name << ": no range for a " << a[1];
  }
  EXPECT_EQ(listed, live) << "cfg/Controller.cfg must list exactly the live knobs of MpcSettings::params()";
}

TEST(ControllerParams, DefaultsAreTheControllers)
{
  const MpcSettings s;
  EXPECT_EQ(s.planner.num_samples, 300);
  EXPECT_EQ(s.horizon, 40);
  EXPECT_DOUBLE_EQ(s.planner.lambda, 0.005);
  EXPECT_DOUBLE_EQ(s.planner.noise_sigma, 5.0);
  EXPECT_EQ(s.replan_every, 1);
  EXPECT_DOUBLE_EQ(s.uncertainty_weight, 0.0);
  EXPECT_EQ(s.planner.warm_start, "shift");
  EXPECT_EQ(s.planner.seed, 0u);
  EXPECT_DOUBLE_EQ(s.goal_tolerance_m, 0.0);
  EXPECT_DOUBLE_EQ(s.latent_tolerance, 0.05);
  EXPECT_EQ(s.visualize_samples, 0);
  EXPECT_EQ(s.planner_config, "");
  EXPECT_EQ(s.check(), "");
  // The planner's other fields keep MppiConfig's defaults.
  const MppiConfig base;
  EXPECT_DOUBLE_EQ(s.planner.max_step, base.max_step);
  EXPECT_EQ(s.planner.init_random_rows, base.init_random_rows);
}

TEST(ControllerParams, NestedKnobsKeepThePlannersNameRangeAndDoc)
{
  int nested = 0;
  for (const auto& p : MpcSettings::params().all())
  {
    const auto* q = MppiConfig::params().find(p.name);
    if (!q)
      continue;
    ++nested;
    EXPECT_EQ(p.doc, q->doc) << p.name;
    EXPECT_EQ(p.lo, q->lo) << p.name;
    EXPECT_EQ(p.hi, q->hi) << p.name;
    EXPECT_EQ(p.choices, q->choices) << p.name;
    EXPECT_EQ(p.live, q->live) << p.name;
  }
  EXPECT_EQ(nested, 5) << "num_samples, lambda, noise_sigma, warm_start, seed";
  EXPECT_EQ(MpcSettings::params().find("max_horizon"), nullptr) << "the controller's horizon sets it";
}

TEST(ControllerParams, BadValuesNameThemselves)
{
  const auto& t = MpcSettings::params();
  MpcSettings s;
  const auto why = thrown([&] { t.set(s, "num_samples", ParamValue(int64_t(0))); });
  EXPECT_NE(why.find("num_samples"), std::string::npos) << why;
  EXPECT_EQ(s.planner.num_samples, 300) << "a rejected value is not applied";
  t.set(s, "num_samples", ParamValue(int64_t(64)));
  EXPECT_EQ(s.planner.num_samples, 64);
  EXPECT_NE(thrown([&] { t.set(s, "num_samples", ParamValue(1.5)); }).find("num_samples"), std::string::npos);
  EXPECT_NE(thrown([&] { t.set(s, "warm_start", ParamValue(std::string("sideways"))); }).find("warm_start"),
            std::string::npos);
  EXPECT_NE(thrown([&] { t.set(s, "goal_tolerance", ParamValue(-1.0)); }).find("goal_tolerance"),
            std::string::npos);
  EXPECT_NE(thrown([&] { t.set(s, "no_such_knob", ParamValue(1.0)); }), "");

  MpcSettings bad;
  bad.planner.num_samples = 0;
  EXPECT_NE(bad.check().find("num_samples"), std::string::npos) << bad.check();
  const auto ctor = thrown([&] { MpcController c(bad); });
  EXPECT_NE(ctor.find("num_samples"), std::string::npos) << ctor;
  MpcController c{MpcSettings()};
  const auto r = c.updateSettings(bad);
  EXPECT_FALSE(r.success);
  EXPECT_NE(r.message.find("num_samples"), std::string::npos) << r.message;

  bad = MpcSettings();
  bad.planner_config = "/no/such/planner.yaml";
  EXPECT_NE(bad.check().find("planner_config"), std::string::npos) << bad.check();
  bad = MpcSettings();
  bad.units.metres_per_pixel = 0.0;
  EXPECT_NE(bad.check().find("metres_per_pixel"), std::string::npos) << bad.check();
}

TEST(ControllerParams, ReadsEveryKnobByItsName)
{
  MpcSettings s;
  MpcSettings::params().read(
      ConfigNode::loadString("num_samples: 64\nhorizon: 12\ngoal_tolerance: 0.5\nwarm_start: reference\n", "test"),
      s);
  EXPECT_EQ(s.planner.num_samples, 64);
  EXPECT_EQ(s.horizon, 12);
  EXPECT_DOUBLE_EQ(s.goal_tolerance_m, 0.5);
  EXPECT_EQ(s.planner.warm_start, "reference");
  EXPECT_DOUBLE_EQ(s.planner.lambda, 0.005) << "absent knobs keep their value";
}

TEST(ControllerParams, PlannerConfigIsTheBaseTheKnobsOverride)
{
  test::TempDir dir;
  const std::string path = dir.file("planner.yaml");
  std::ofstream(path) << "planner:\n  num_samples: 999\n  max_step: 1.0\n  init_random_rows: 3\n"
                         "  costs: [{type: goal}, {type: uncertainty, weight: 0.5, gamma: 0.8}]\n";
  MpcSettings s;
  s.planner_config = path;
  s.horizon = 12;
  s.uncertainty_weight = 0.25;
  s.overrides = {"horizon", "uncertainty_weight"};
  ASSERT_EQ(s.check(), "");
  const MppiConfig c = plannerConfig(s);
  EXPECT_EQ(c.num_samples, 999) << "a knob not set keeps the file's value";
  s.overrides.insert("num_samples");
  EXPECT_EQ(plannerConfig(s).num_samples, 300) << "a knob set overrides the file";
  EXPECT_DOUBLE_EQ(c.max_step, 1.0) << "the file sets what no knob does";
  EXPECT_EQ(c.init_random_rows, 3);
  EXPECT_EQ(c.max_horizon, 12);
  ASSERT_EQ(c.costs.size(), 2u);
  EXPECT_EQ(c.costs[1].at("type"), "uncertainty");
  EXPECT_DOUBLE_EQ(c.costs[1].at("weight").get<double>(), 0.25);
  EXPECT_DOUBLE_EQ(c.costs[1].at("gamma").get<double>(), 0.8);
}

TEST(ControllerParams, UncertaintyWeightAddsTheTermOnlyWhenPositive)
{
  MpcSettings s;
  const auto count = [](const MppiConfig& c) {
    int n = 0;
    for (const auto& e : c.costs)
      n += e.at("type") == "uncertainty";
    return n;
  };
  EXPECT_EQ(count(plannerConfig(s)), 0);
  s.uncertainty_weight = 0.1;
  const auto c = plannerConfig(s);
  ASSERT_EQ(count(c), 1);
  EXPECT_EQ(c.costs.size(), MppiConfig().costs.size() + 1);
  EXPECT_DOUBLE_EQ(c.costs.back().at("weight").get<double>(), 0.1);
  EXPECT_EQ(c.check(), "");
}

}  // namespace control
}  // namespace pldm
