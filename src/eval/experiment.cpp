#include "pldm/eval/experiment.h"

#include "pldm/common/hash.h"
#include "pldm/data/trajectory_dataset.h"
#include "pldm/data/two_rooms_generator.h"
#include "pldm/train/checkpoint.h"

#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <stdexcept>

namespace pldm
{
namespace eval
{
namespace fs = std::filesystem;

namespace
{
[[noreturn]] void fail(const std::string& file, const std::string& key, const std::string& what)
{
  throw ConfigError(fmt::format("{}: `{}` {}", file, key, what));
}

/// Deep merge: maps merge key by key, anything else replaces.
void mergeInto(YAML::Node base, const YAML::Node& over)
{
  for (const auto& kv : over)
  {
    const auto key = kv.first.as<std::string>();
    if (kv.second.IsMap() && base[key] && base[key].IsMap())
      mergeInto(base[key], kv.second);
    else
      base[key] = YAML::Clone(kv.second);
  }
}

/// Dataset paths in a point's overrides are relative to the experiment file.
void absolutizeDataPaths(YAML::Node train, const fs::path& dir)
{
  if (!train["data"] || !train["data"].IsMap())
    return;
  for (const char* key : {"generate", "dataset"})
  {
    auto v = train["data"][key];
    if (v && v.IsScalar() && !v.as<std::string>().empty() && fs::path(v.as<std::string>()).is_relative())
      train["data"][key] = (dir / v.as<std::string>()).lexically_normal().string();
  }
}

std::string sanitize(const std::string& label)
{
  std::string s;
  for (char c : label)
    s += (std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '-') ? c : '_';
  return s.empty() ? "point" : s;
}

std::string hashJson(const nlohmann::json& j)
{
  const std::string s = j.dump();
  return fmt::format("{:016x}", fnv1a(kFnv1aOffset, s.data(), s.size()));
}

void writeJsonAtomic(const fs::path& path, const nlohmann::json& j)
{
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp);
    out << j.dump(1) << "\n";
    if (!out)
      throw std::runtime_error(fmt::format("cannot write {}", tmp.string()));
  }
  fs::rename(tmp, path);
}

/// The thread count changes speed, not results; it must not invalidate finished runs.
nlohmann::json withoutThreads(nlohmann::json j)
{
  if (j.contains("train") && j["train"].contains("run"))
    j["train"]["run"].erase("threads");
  return j;
}

nlohmann::json readJson(const fs::path& path)
{
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}
}  // namespace

ExperimentConfig ExperimentConfig::fromFile(const std::string& path)
{
  if (!fs::exists(path))
    throw ConfigError(fmt::format("experiment file {} does not exist", path));
  YAML::Node root;
  try
  {
    root = YAML::LoadFile(path);
  }
  catch (const YAML::Exception& e)
  {
    throw ConfigError(fmt::format("{}: not valid YAML: {}", path, e.what()));
  }
  if (!root.IsMap())
    throw ConfigError(fmt::format("{}: expected a mapping at the top level", path));
  const std::set<std::string> known = {"name",     "knob",        "log_x",  "train", "eval", "seeds",
                                       "episodes", "max_steps",   "transitions", "points", "paper"};
  for (const auto& kv : root)
    if (!known.count(kv.first.as<std::string>()))
      fail(path, kv.first.as<std::string>(), "is not a known key (name, knob, log_x, train, eval, seeds, episodes, "
                                             "max_steps, transitions, points, paper)");
  ExperimentConfig c;
  c.source_file = path;
  const fs::path dir = fs::absolute(path).parent_path();
  auto str = [&](const char* key) {
    if (!root[key] || !root[key].IsScalar() || root[key].as<std::string>().empty())
      fail(path, key, "is required (a string)");
    return root[key].as<std::string>();
  };
  auto integer = [&](const char* key, int64_t def, int64_t lo, int64_t hi) {
    if (!root[key])
      return def;
    int64_t v = 0;
    try
    {
      v = root[key].as<int64_t>();
    }
    catch (const YAML::Exception&)
    {
      fail(path, key, "must be an integer");
    }
    if (v < lo || v > hi)
      fail(path, key, fmt::format("= {} is outside [{}, {}]", v, lo, hi));
    return v;
  };
  c.name = str("name");
  c.knob = str("knob");
  c.log_x = root["log_x"] ? root["log_x"].as<bool>() : false;
  for (auto [key, out] : {std::pair<const char*, std::string*>{"train", &c.train_file}, {"eval", &c.eval_file}})
  {
    *out = (dir / str(key)).lexically_normal().string();
    if (!fs::exists(*out))
      fail(path, key, fmt::format("= {} does not exist", *out));
  }
  if (root["seeds"])
  {
    if (!root["seeds"].IsSequence() || root["seeds"].size() == 0 || root["seeds"].size() > 20)
      fail(path, "seeds", "must be a list of 1 to 20 integers");
    c.seeds.clear();
    for (const auto& s : root["seeds"])
      c.seeds.push_back(s.as<uint64_t>());
  }
  c.episodes = static_cast<int>(integer("episodes", c.episodes, 1, 100000));
  c.max_steps = integer("max_steps", 0, 0, 1000000000);
  c.transitions = integer("transitions", 0, 0, 1000000000);
  if (!root["points"] || !root["points"].IsSequence() || root["points"].size() == 0)
    fail(path, "points", "must be a non-empty list");
  std::set<std::string> labels;
  for (size_t i = 0; i < root["points"].size(); ++i)
  {
    const auto p = root["points"][i];
    const std::string where = fmt::format("points[{}]", i);
    if (!p.IsMap() || !p["label"])
      fail(path, where, "needs a `label`");
    for (const auto& kv : p)
    {
      const auto k = kv.first.as<std::string>();
      if (k != "label" && k != "x" && k != "train" && k != "eval")
        fail(path, where + "." + k, "is not a known key (label, x, train, eval)");
    }
    SweepPoint sp;
    sp.label = p["label"].as<std::string>();
    if (!labels.insert(sp.label).second)
      fail(path, where + ".label", fmt::format("= {} appears twice", sp.label));
    try
    {
      sp.x = p["x"] ? p["x"].as<double>() : std::stod(sp.label);
    }
    catch (const std::exception&)
    {
      sp.x = static_cast<double>(i);
    }
    for (auto [key, out] : {std::pair<const char*, YAML::Node*>{"train", &sp.train}, {"eval", &sp.eval}})
    {
      if (p[key] && !p[key].IsMap())
        fail(path, where + "." + key, "must be a mapping of config overrides");
      *out = p[key] ? YAML::Clone(p[key]) : YAML::Node(YAML::NodeType::Map);
    }
    absolutizeDataPaths(sp.train, dir);
    c.points.push_back(sp);
  }
  if (root["paper"])
  {
    if (!root["paper"].IsMap())
      fail(path, "paper", "must map point labels to the paper's numbers");
    for (const auto& kv : root["paper"])
    {
      if (!labels.count(kv.first.as<std::string>()))
        fail(path, "paper." + kv.first.as<std::string>(), "names no point");
      c.paper.emplace_back(kv.first.as<std::string>(), kv.second.as<std::string>());
    }
  }
  return c;
}

ResolvedRun resolveRun(const ExperimentConfig& cfg, size_t point, uint64_t seed)
{
  if (point >= cfg.points.size())
    throw std::out_of_range(fmt::format("resolveRun: point {} of {}", point, cfg.points.size()));
  const SweepPoint& p = cfg.points[point];
  ResolvedRun r;
  {
    YAML::Node t = YAML::LoadFile(cfg.train_file);
    mergeInto(t, p.train);
    if (cfg.transitions > 0)
      t["data"]["transitions"] = cfg.transitions;
    if (cfg.max_steps > 0)
      t["optim"]["max_steps"] = cfg.max_steps;
    t["run"]["seed"] = seed;
    const auto node = ConfigNode::loadString(
        YAML::Dump(t), fmt::format("{} (point `{}`, train config {})", cfg.source_file, p.label, cfg.train_file));
    r.train = train::TrainConfig::fromConfig(node, fs::path(cfg.train_file).parent_path().string());
    node.checkNoUnknownKeys();
  }
  {
    YAML::Node e = YAML::LoadFile(cfg.eval_file);
    mergeInto(e, p.eval);
    e["eval"]["episodes"] = cfg.episodes;
    const auto node = ConfigNode::loadString(
        YAML::Dump(e), fmt::format("{} (point `{}`, eval config {})", cfg.source_file, p.label, cfg.eval_file));
    r.planner = plan::MppiConfig::fromConfig(node.child("planner"));
    r.eval = EvalConfig::fromConfig(node.child("eval"));
    node.checkNoUnknownKeys();
  }
  return r;
}

nlohmann::json runSweep(const ExperimentConfig& cfg, const SweepOptions& o)
{
  auto log = [&](const std::string& s) {
    if (o.log)
      o.log(s);
  };
  const fs::path out(o.output_dir);
  fs::create_directories(out);
  nlohmann::json results = {{"name", cfg.name},       {"knob", cfg.knob},   {"log_x", cfg.log_x},
                            {"experiment", cfg.source_file}, {"seeds", cfg.seeds}, {"points", nlohmann::json::array()},
                            {"complete", false}};
  bool complete = true;
  // Points that differ only in evaluation settings (e.g. the re-plan interval) share datasets and models.
  std::map<std::string, std::string> datasets;  // generator config + size -> file
  std::map<std::string, fs::path> models;       // resolved training config -> run folder
  for (size_t i = 0; i < cfg.points.size() && complete; ++i)
  {
    const SweepPoint& p = cfg.points[i];
    const fs::path pdir = out / sanitize(p.label);
    fs::create_directories(pdir);
    nlohmann::json pj = {{"label", p.label}, {"x", p.x}, {"runs", nlohmann::json::array()}};
    for (const auto& [label, value] : cfg.paper)
      if (label == p.label)
        pj["paper"] = value;
    // One dataset per point, shared by its seeds (the seeds vary the model, as in the paper).
    ResolvedRun first = resolveRun(cfg, i, cfg.seeds.front());
    std::string dataset = first.train.dataset;
    const std::string data_key = first.train.generate + "#" + std::to_string(first.train.generate_transitions);
    if (dataset.empty() && datasets.count(data_key))
      dataset = datasets[data_key];
    else if (dataset.empty())
    {
      dataset = (pdir / "dataset.npz").string();
      if (!fs::exists(dataset))
      {
        ConfigNode root = ConfigNode::loadFile(first.train.generate);
        auto dc = data::TwoRoomsDatasetConfig::fromConfig(root);
        root.checkNoUnknownKeys();
        if (first.train.generate_transitions > 0)
          dc.transitions = first.train.generate_transitions;
        log(fmt::format("point {}: generating {} ({} transitions)", p.label, dc.name, dc.transitions));
        data::saveDataset(dataset, data::generateTwoRoomsDataset(dc));
      }
      datasets[data_key] = dataset;
    }
    std::vector<double> rates, replan, train_s;
    for (uint64_t seed : cfg.seeds)
    {
      ResolvedRun r = resolveRun(cfg, i, seed);
      r.train.dataset = dataset;
      if (o.max_steps_override > 0)
        r.train.optim.max_steps = o.max_steps_override;
      if (o.episodes_override > 0)
        r.eval.episodes = o.episodes_override;
      r.train.run.threads = o.threads;
      const nlohmann::json resolved = {{"train", r.train.toJson()},
                                       {"planner", r.planner.toJson()},
                                       {"eval", r.eval.toJson()}};
      const std::string hash = hashJson(withoutThreads(resolved));
      const std::string train_key = hashJson(withoutThreads({{"train", r.train.toJson()}}));
      const fs::path rdir = pdir / fmt::format("seed{}", seed);
      const fs::path eval_path = rdir / "eval.json";
      nlohmann::json ej;
      if (fs::exists(eval_path) && readJson(eval_path).value("config_hash", "") == hash)
      {
        ej = readJson(eval_path);
        if (ej.contains("model_dir"))
          models.emplace(train_key, fs::path(ej["model_dir"].get<std::string>()));
        log(fmt::format("point {} seed {}: done before ({}), success {:.1f} %", p.label, seed, eval_path.string(),
                        100.0 * ej.at("success_rate").get<double>()));
      }
      else
      {
        fs::create_directories(rdir);
        fs::path model_dir = rdir;
        nlohmann::json tj;
        if (models.count(train_key) && models[train_key] != rdir)
        {
          model_dir = models[train_key];
          tj = readJson(model_dir / "train.json");
          log(fmt::format("point {} seed {}: same training config as {}, reusing its model", p.label, seed,
                          model_dir.string()));
        }
        else if (const fs::path train_path = rdir / "train.json";
                 fs::exists(train_path) && readJson(train_path).value("config_hash", "") == train_key)
          tj = readJson(train_path);
        else
        {
          // A finished run of another config, or an interrupted one, must not be mixed into this point.
          const bool other_finished = fs::exists(train_path);
          const bool other_partial = !other_finished && fs::exists(rdir / "checkpoint.pt") &&
                                     fs::exists(rdir / "config.json") &&
                                     withoutThreads({{"train", readJson(rdir / "config.json")}}) !=
                                         withoutThreads({{"train", r.train.toJson()}});
          if (other_finished || other_partial)
            throw std::runtime_error(fmt::format("{} holds a run with another config; move it away or use another "
                                                 "--output (nothing was overwritten)", rdir.string()));
          const bool resume = fs::exists(rdir / "checkpoint.pt");
          log(fmt::format("point {} seed {}: {} training ({} steps) in {}", p.label, seed,
                          resume ? "resuming" : "starting", r.train.optim.max_steps, rdir.string()));
          train::Trainer trainer(r.train, rdir.string(), resume);
          const auto tr = trainer.run(o.stop);
          if (tr.interrupted)
          {
            complete = false;
            break;
          }
          tj = {{"config_hash", train_key}, {"seconds", tr.seconds}, {"steps", tr.steps}, {"final_losses", tr.final_losses}};
          writeJsonAtomic(train_path, tj);
        }
        models[train_key] = model_dir;
        auto lm = train::loadModel((model_dir / "checkpoint.pt").string());
        const auto geometry = train::checkpointGeometry(lm.meta);
        std::unique_ptr<LocationProbe> probe;
        if (fs::exists(model_dir / "probe.pt"))
          probe = std::make_unique<LocationProbe>((model_dir / "probe.pt").string());
        log(fmt::format("point {} seed {}: evaluating {} episodes", p.label, seed, r.eval.episodes));
        const auto rep = evaluateTwoRooms(lm.model, lm.meta.normalizer, geometry, r.planner, r.eval, probe.get());
        ej = rep.toJson();
        ej["config_hash"] = hash;
        ej["train_seconds"] = tj.at("seconds");
        ej["model_dir"] = model_dir.string();
        ej["config"] = resolved;
        writeJsonAtomic(eval_path, ej);
        log(fmt::format("point {} seed {}: success {:.1f} % ({}/{}), re-plan median {:.1f} ms", p.label, seed,
                        100.0 * rep.success_rate, rep.successes, rep.episodes, rep.replan_ms_median));
      }
      rates.push_back(ej.at("success_rate").get<double>());
      replan.push_back(ej.at("replan_ms_median").get<double>());
      train_s.push_back(ej.value("train_seconds", 0.0));
      pj["runs"].push_back({{"seed", seed},
                            {"success_rate", rates.back()},
                            {"replan_ms_median", replan.back()},
                            {"train_seconds", train_s.back()},
                            {"dir", rdir.string()}});
    }
    if (!rates.empty())
    {
      double mean = 0.0, var = 0.0;
      for (double v : rates)
        mean += v / rates.size();
      for (double v : rates)
        var += (v - mean) * (v - mean) / std::max<size_t>(1, rates.size() - 1);
      pj["success_mean"] = mean;
      pj["success_stderr"] = rates.size() > 1 ? std::sqrt(var / rates.size()) : 0.0;
      pj["replan_ms_median"] = percentile(replan, 0.5);
      pj["train_seconds_mean"] = [&] {
        double s = 0.0;
        for (double v : train_s)
          s += v / train_s.size();
        return s;
      }();
      results["points"].push_back(pj);
    }
    results["complete"] = complete && i + 1 == cfg.points.size();
    writeJsonAtomic(out / "results.json", results);
  }
  return results;
}

std::string resultsMarkdown(const nlohmann::json& r)
{
  std::string s = fmt::format("| {} | PLDM here (mean ± s.e., {} seeds) | paper | train s | re-plan ms |\n|---|---|---|---|---|\n",
                              r.value("knob", "point"), r.at("seeds").size());
  for (const auto& p : r.at("points"))
    s += fmt::format("| {} | {:.1f} ± {:.1f} % | {} | {:.0f} | {:.1f} |\n", p.at("label").get<std::string>(),
                     100.0 * p.at("success_mean").get<double>(), 100.0 * p.at("success_stderr").get<double>(),
                     p.value("paper", "-"), p.value("train_seconds_mean", 0.0), p.value("replan_ms_median", 0.0));
  return s;
}

}  // namespace eval
}  // namespace pldm
