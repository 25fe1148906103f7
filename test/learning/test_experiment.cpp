// pldm_experiment's sweep runner: configs resolve and validate per point, a tiny sweep runs end to end, a finished
// run is never redone, and the command-line tool writes the results table and the plot.

#include "pldm/eval/experiment.h"
#include "../core/test_util.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace pldm
{
namespace eval
{
namespace
{
namespace fs = std::filesystem;

/// Writes an experiment file into `dir` whose base configs are the test's tiny model and an easy evaluation.
std::string writeExperiment(const test::TempDir& dir, const std::string& points, const std::string& extra = "")
{
  std::ofstream(dir.file("eval.yaml")) << "planner: {num_samples: 100, max_horizon: 20}\n"
                                          "eval: {level: easy, max_steps: 30, batch_envs: 4, record_paths: 0}\n";
  const std::string path = dir.file("exp.yaml");
  std::ofstream(path) << "name: tiny_sweep\nknob: latent size\n"
                      << "train: " << test::source("test/data/tiny_train.yaml") << "\n"
                      << "eval: eval.yaml\nseeds: [5]\nepisodes: 2\nmax_steps: 30\n"
                      << extra << "points:\n"
                      << points;
  return path;
}

const char* kTwoPoints = "  - {label: \"8\", train: {model: {latent_dim: 8}}}\n"
                         "  - {label: \"16\", train: {model: {latent_dim: 16}}, eval: {planner: {num_samples: 50}}}\n";

TEST(Experiment, PointsOverrideTheBaseConfigs)
{
  test::TempDir dir;
  const auto cfg = ExperimentConfig::fromFile(writeExperiment(dir, kTwoPoints));
  ASSERT_EQ(cfg.points.size(), 2u);
  EXPECT_DOUBLE_EQ(cfg.points[1].x, 16.0);
  const auto a = resolveRun(cfg, 0, 5), b = resolveRun(cfg, 1, 9);
  EXPECT_EQ(a.train.model.latent_dim, 8);
  EXPECT_EQ(b.train.model.latent_dim, 16);
  EXPECT_EQ(a.train.model.hidden, 64);  // from the base config
  EXPECT_EQ(a.train.optim.max_steps, 30);  // the experiment-wide override
  EXPECT_EQ(b.train.run.seed, 9u);
  EXPECT_EQ(a.method, "pldm");
  EXPECT_EQ(a.eval_settings.at("planner").at("num_samples"), 100);
  EXPECT_EQ(b.eval_settings.at("planner").at("num_samples"), 50);
  EXPECT_EQ(b.eval_settings.at("eval").at("level"), "easy");
  // The base config's relative dataset path still resolves against the base config's folder.
  EXPECT_TRUE(fs::exists(a.train.generate)) << a.train.generate;
}

TEST(Experiment, BadExperimentsNameTheProblem)
{
  test::TempDir dir;
  auto error = [&](const std::string& points, const std::string& extra = "") {
    try
    {
      const auto cfg = ExperimentConfig::fromFile(writeExperiment(dir, points, extra));
      for (size_t i = 0; i < cfg.points.size(); ++i)
        resolveRun(cfg, i, 1);
    }
    catch (const std::exception& e)
    {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(error("  - {label: a}\n  - {label: a}\n").find("appears twice"), std::string::npos);
  EXPECT_NE(error("  - {label: a, trian: {}}\n").find("points[0].trian"), std::string::npos);
  const auto typo = error("  - {label: a, train: {model: {latnt_dim: 8}}}\n");
  EXPECT_NE(typo.find("latnt_dim"), std::string::npos) << typo;
  EXPECT_NE(typo.find("point `a`"), std::string::npos) << typo;
  const auto bound = error("  - {label: a, train: {model: {latent_dim: -3}}}\n");
  EXPECT_NE(bound.find("latent_dim"), std::string::npos) << bound;
  EXPECT_NE(error("  - {label: a}\n", "transitions: -5\n").find("transitions"), std::string::npos);
  EXPECT_NE(error("  - {label: a}\n", "paper: {b: \"1\"}\n").find("names no point"), std::string::npos);
  EXPECT_NE(error("").find("points"), std::string::npos);
  EXPECT_THROW(ExperimentConfig::fromFile(dir.file("missing.yaml")), ConfigError);
}

TEST(Experiment, EveryShippedSweepResolvesForEverySeed)
{
  int n = 0;
  for (const auto& e : fs::directory_iterator(test::source("config/experiments")))
  {
    if (e.path().extension() != ".yaml")
      continue;
    SCOPED_TRACE(e.path().string());
    const auto cfg = ExperimentConfig::fromFile(e.path().string());
    EXPECT_FALSE(cfg.points.empty());
    for (size_t i = 0; i < cfg.points.size(); ++i)
      for (auto seed : cfg.seeds)
        EXPECT_NO_THROW(resolveRun(cfg, i, seed)) << cfg.points[i].label;
    ++n;
  }
  EXPECT_GE(n, 7);
}

// A point that resolves to the same run as another measures nothing new. This caught dataset_size.yaml, whose points
// named different generator files but inherited fast.yaml's 300k override, i.e. the same data at every "size".
TEST(Experiment, EveryShippedSweepPointRunsSomethingDifferent)
{
  for (const auto& e : fs::directory_iterator(test::source("config/experiments")))
  {
    if (e.path().extension() != ".yaml")
      continue;
    SCOPED_TRACE(e.path().string());
    const auto cfg = ExperimentConfig::fromFile(e.path().string());
    std::map<std::string, std::string> seen;  // what a point runs -> its label
    for (size_t i = 0; i < cfg.points.size(); ++i)
    {
      const ResolvedRun r = resolveRun(cfg, i, cfg.seeds.front());
      nlohmann::json train = r.train.toJson();
      nlohmann::json data = train["data"];
      if (!r.train.generate.empty())
      {
        data = generatedDatasetConfig(r.train);
        data.erase("name");  // a name is not a dataset property
      }
      train.erase("data");
      const std::string key =
          nlohmann::json({{"data", data}, {"train", train}, {"settings", r.eval_settings}})
              .dump();
      const auto [it, fresh] = seen.emplace(key, cfg.points[i].label);
      EXPECT_TRUE(fresh) << "point " << cfg.points[i].label << " runs exactly what point " << it->second << " runs";
    }
  }
}

TEST(Experiment, AStopRequestEndsARunningEvaluationAndTheSameCommandResumes)
{
  test::TempDir dir;
  const auto cfg = ExperimentConfig::fromFile(writeExperiment(dir, kTwoPoints));
  std::atomic<bool> stop{false};
  SweepOptions o;
  o.output_dir = dir.file("out");
  o.stop = &stop;
  std::vector<std::string> lines;
  o.log = [&](const std::string& s) {
    lines.push_back(s);
    if (s.find("evaluating") != std::string::npos)
      stop = true;  // as Ctrl-C would, once the first evaluation has begun
  };
  const auto r = runSweep(cfg, o);
  EXPECT_FALSE(r.at("complete").get<bool>());
  const fs::path run = fs::path(o.output_dir) / "8" / "seed5";
  EXPECT_TRUE(fs::exists(run / "checkpoint.pt"));  // the training is kept
  EXPECT_FALSE(fs::exists(run / "eval.json"));     // the cut evaluation is not
  EXPECT_FALSE(fs::exists(fs::path(o.output_dir) / "16"));
  bool said = false;
  for (const auto& l : lines)
    said = said || l.find("stopped during its evaluation") != std::string::npos;
  EXPECT_TRUE(said);
  stop = false;
  o.log = nullptr;
  const auto again = runSweep(cfg, o);
  EXPECT_TRUE(again.at("complete").get<bool>());
  EXPECT_TRUE(fs::exists(run / "eval.json"));
}

TEST(Experiment, GeneratedDatasetConfigAppliesTheSizeOverride)
{
  train::TrainConfig t;
  EXPECT_THROW(generatedDatasetConfig(t), std::invalid_argument);
  t.generate = test::source("config/two_rooms/datasets/size_634.yaml");
  EXPECT_EQ(generatedDatasetConfig(t).at("transitions"), 634);
  t.generate_transitions = 5000;
  EXPECT_EQ(generatedDatasetConfig(t).at("transitions"), 5000);
}

TEST(Experiment, TinySweepRunsAndResumesWithoutRedoingWork)
{
  test::TempDir dir;
  const auto cfg = ExperimentConfig::fromFile(writeExperiment(dir, kTwoPoints));
  SweepOptions o;
  o.output_dir = dir.file("out");
  const auto r = runSweep(cfg, o);
  ASSERT_TRUE(r.at("complete").get<bool>());
  ASSERT_EQ(r.at("points").size(), 2u);
  for (const auto& p : r.at("points"))
  {
    const double s = p.at("success_mean").get<double>();
    EXPECT_GE(s, 0.0);
    EXPECT_LE(s, 1.0);
    EXPECT_EQ(p.at("runs").size(), 1u);
  }
  const fs::path eval_json = fs::path(o.output_dir) / "8" / "seed5" / "eval.json";
  ASSERT_TRUE(fs::exists(eval_json));
  EXPECT_TRUE(fs::exists(fs::path(o.output_dir) / "results.json"));
  const auto before = fs::last_write_time(eval_json);
  std::vector<std::string> lines;
  o.log = [&](const std::string& s) { lines.push_back(s); };
  const auto again = runSweep(cfg, o);
  EXPECT_EQ(fs::last_write_time(eval_json), before);  // reused, not recomputed
  EXPECT_EQ(again.at("points"), r.at("points"));
  bool reused = false;
  for (const auto& l : lines)
    reused = reused || l.find("done before") != std::string::npos;
  EXPECT_TRUE(reused);
  EXPECT_NE(resultsMarkdown(r).find("| 16 |"), std::string::npos);
  // A different config for the same folder is refused rather than mixed in.
  auto changed = cfg;
  changed.points[0].train["model"]["hidden"] = 32;
  EXPECT_THROW(runSweep(changed, o), std::runtime_error);
}

TEST(Experiment, MethodsWithoutTrainingRunOncePerPointWithNoModel)
{
  test::TempDir dir;
  std::ofstream(dir.file("chase.yaml")) << "random: {max_norm: 1.84}\n"
                                           "eval: {task: chase, episodes: 4, max_steps: 30, batch_envs: 4, "
                                           "record_paths: 0}\n";
  const std::string path = dir.file("exp.yaml");
  std::ofstream(path) << "name: floors\nknob: chaser speed\nseeds: [5, 6]\nepisodes: 4\n"
                         "methods:\n"
                         "  - {name: zero, env: two_rooms, eval: chase.yaml}\n"
                         "  - {name: random, env: two_rooms, eval: chase.yaml}\n"
                         "points:\n"
                         "  - {label: \"0\", eval: {eval: {chaser_speed: 0.0}}}\n"
                         "  - {label: \"1\", eval: {eval: {chaser_speed: 1.0}}}\n";
  const auto cfg = ExperimentConfig::fromFile(path);
  EXPECT_EQ(resolveRun(cfg, 0, 0, 5).train.env, "two_rooms");
  EXPECT_FALSE(resolveRun(cfg, 0, 0, 5).trained);
  SweepOptions o;
  o.output_dir = dir.file("out");
  const auto r = runSweep(cfg, o);
  ASSERT_TRUE(r.at("complete").get<bool>());
  ASSERT_EQ(r.at("methods").size(), 2u);
  for (const auto& m : r.at("methods"))
    for (const auto& p : m.at("points"))
      EXPECT_EQ(p.at("runs").size(), 1u) << "a method without a model is not repeated per training seed";
  // A still chaser never catches a still agent that starts 8 px or more away.
  EXPECT_EQ(r.at("methods")[0].at("points")[0].at("success_mean").get<double>(), 1.0);
  EXPECT_TRUE(fs::exists(fs::path(o.output_dir) / "zero" / "0" / "seed5" / "eval.json"));
  EXPECT_FALSE(fs::exists(fs::path(o.output_dir) / "zero" / "0" / "seed5" / "checkpoint.pt"));
  // A method that trains needs its training config, and one without training its environment.
  std::ofstream(path) << "name: bad\nknob: k\nmethods:\n  - {name: pldm, env: two_rooms, eval: chase.yaml}\n"
                         "points:\n  - {label: a}\n";
  EXPECT_THROW(resolveRun(ExperimentConfig::fromFile(path), 0, 0, 101), ConfigError);
  std::ofstream(path) << "name: bad\nknob: k\nmethods:\n  - {name: zero, eval: chase.yaml}\npoints:\n  - {label: a}\n";
  EXPECT_THROW(ExperimentConfig::fromFile(path), ConfigError);
}

TEST(Experiment, ShardsSplitTheRunsAndAnUnshardedInvocationCollectsThem)
{
  test::TempDir dir;
  const auto cfg = ExperimentConfig::fromFile(writeExperiment(dir, kTwoPoints));
  SweepOptions o;
  o.output_dir = dir.file("out");
  o.shard_count = 2;
  o.shard_index = 1;
  const auto second = runSweep(cfg, o);  // run 1 (point 16) only
  EXPECT_FALSE(second.at("complete").get<bool>());
  EXPECT_FALSE(fs::exists(fs::path(o.output_dir) / "8" / "seed5" / "eval.json"));
  EXPECT_TRUE(fs::exists(fs::path(o.output_dir) / "16" / "seed5" / "eval.json"));
  o.shard_index = 0;
  const auto first = runSweep(cfg, o);  // run 0, and run 1 from shard 1's evaluation
  EXPECT_TRUE(first.at("complete").get<bool>());
  std::vector<std::string> lines;
  o.shard_count = 1;
  o.shard_index = 0;
  o.log = [&](const std::string& s) { lines.push_back(s); };
  const auto all = runSweep(cfg, o);
  EXPECT_TRUE(all.at("complete").get<bool>());
  EXPECT_EQ(all.at("points"), first.at("points"));
  for (const auto& l : lines)
    EXPECT_EQ(l.find("training"), std::string::npos) << l;  // nothing trained again
}

// A job array's task runs one run by its number; a collection trains nothing and lists what is still to do; the
// dataset job generates data and trains nothing.
TEST(Experiment, OneRunByNumberACollectionAndTheDatasetJob)
{
  test::TempDir dir;
  const auto cfg = ExperimentConfig::fromFile(writeExperiment(dir, kTwoPoints));
  SweepOptions o;
  o.output_dir = dir.file("data_only");
  o.mode = SweepMode::kDatasets;
  const auto data = runSweep(cfg, o);
  bool any_npz = false, any_model = false;
  for (const auto& f : fs::recursive_directory_iterator(o.output_dir))
  {
    any_npz = any_npz || f.path().extension() == ".npz";
    any_model = any_model || f.path().filename() == "checkpoint.pt" || f.path().filename() == "eval.json";
  }
  EXPECT_TRUE(any_npz) << "the dataset job generates the points' data";
  EXPECT_FALSE(any_model) << "and trains nothing";
  ASSERT_EQ(data.at("runs").size(), 2u);

  o.output_dir = dir.file("out");
  o.mode = SweepMode::kRun;
  o.run_index = 1;
  const auto one = runSweep(cfg, o);
  EXPECT_FALSE(one.at("complete").get<bool>());
  EXPECT_FALSE(fs::exists(fs::path(o.output_dir) / "8" / "seed5" / "eval.json"));
  EXPECT_TRUE(fs::exists(fs::path(o.output_dir) / "16" / "seed5" / "eval.json"));
  EXPECT_FALSE(fs::exists(fs::path(o.output_dir) / "results.json")) << "a task leaves results.json to --collect";
  o.run_index = 2;
  EXPECT_THROW(runSweep(cfg, o), std::invalid_argument) << "there is no run 2";

  std::vector<std::string> lines;
  o.run_index = -1;
  o.mode = SweepMode::kCollect;
  o.log = [&](const std::string& l) { lines.push_back(l); };
  const auto partial = runSweep(cfg, o);
  EXPECT_FALSE(partial.at("complete").get<bool>());
  const auto& runs = partial.at("runs");
  ASSERT_EQ(runs.size(), 2u);
  EXPECT_EQ(runs[0].at("index"), 0);
  EXPECT_FALSE(runs[0].at("done").get<bool>());
  EXPECT_TRUE(runs[1].at("done").get<bool>());
  EXPECT_EQ(partial.at("points").size(), 1u) << "the finished point is reported";
  for (const auto& l : lines)
    EXPECT_EQ(l.find("training"), std::string::npos) << l;
  EXPECT_FALSE(fs::exists(fs::path(o.output_dir) / "8" / "seed5" / "checkpoint.pt"));
}

// pldm_experiment --backend slurm writes the three job scripts and submits them chained through sbatch (a
// stand-in here that records its arguments); the array's task command is the local one, and submitting again
// submits only the runs not yet done. --collect exits 3 while a run is missing.
TEST(Experiment, ToolSubmitsTheRunsNotDoneAsASlurmArray)
{
  test::TempDir dir;
  const auto path = writeExperiment(dir, kTwoPoints);
  const std::string bin = dir.file("bin"), calls = dir.file("sbatch_calls.txt");
  fs::create_directories(bin);
  std::ofstream(bin + "/sbatch") << "#!/bin/bash\necho \"$*\" >> " << calls << "\n"
                                 << "echo $(( $(wc -l < " << calls << ") + 100 ))\n";
  fs::permissions(bin + "/sbatch", fs::perms::owner_all);
  const std::string exe = std::string(PLDM_BIN_DIR) + "/pldm_experiment " + path + " --output " + dir.file("out");
  const std::string with_sbatch = "PATH=" + bin + ":$PATH " + exe;
  const auto dry = test::run(with_sbatch + " --backend slurm --dry-run --partition cpu");
  ASSERT_EQ(dry.exit_code, 0) << dry.output;
  EXPECT_NE(dry.output.find("#SBATCH --partition=cpu"), std::string::npos) << dry.output;
  EXPECT_FALSE(fs::exists(calls)) << "a dry run submits nothing";

  const auto sub = test::run(with_sbatch + " --backend slurm --partition cpu --time 1:00:00 --cpus-per-task 2");
  ASSERT_EQ(sub.exit_code, 0) << sub.output;
  std::ifstream in(calls);
  std::vector<std::string> c;
  for (std::string l; std::getline(in, l);)
    c.push_back(l);
  ASSERT_EQ(c.size(), 3u) << sub.output;
  EXPECT_NE(c[0].find("datasets.sbatch"), std::string::npos) << c[0];
  EXPECT_NE(c[1].find("--dependency=afterok:101 --array=0-1"), std::string::npos) << c[1];
  EXPECT_NE(c[2].find("--dependency=afterany:102"), std::string::npos) << c[2];
  const std::string array = dir.file("out/slurm/array.sbatch");
  std::ifstream script(array);
  const std::string text((std::istreambuf_iterator<char>(script)), std::istreambuf_iterator<char>());
  for (const char* want : {"#SBATCH --cpus-per-task=2", "#SBATCH --time=1:00:00", "--run-index \"$SLURM_ARRAY_TASK_ID\"",
                           "--threads 2"})
    EXPECT_NE(text.find(want), std::string::npos) << want << " in\n" << text;

  // Task 1 runs as the cluster would run it; a collection then lists run 0 as missing.
  const auto task = test::run("SLURM_ARRAY_TASK_ID=1 bash " + array);
  ASSERT_EQ(task.exit_code, 0) << task.output;
  const auto missing = test::run(exe + " --collect");
  EXPECT_EQ(missing.exit_code, 3) << missing.output;
  EXPECT_NE(missing.output.find("not done: run 0"), std::string::npos) << missing.output;
  const auto again = test::run(with_sbatch + " --backend slurm");
  ASSERT_EQ(again.exit_code, 0) << again.output;
  std::ifstream in2(calls);
  std::string l, last_array;
  while (std::getline(in2, l))
    if (l.find("--array=") != std::string::npos)
      last_array = l;
  EXPECT_NE(last_array.find("--array=0 "), std::string::npos) << "only run 0 is submitted again: " << last_array;
  ASSERT_EQ(test::run("SLURM_ARRAY_TASK_ID=0 bash " + array).exit_code, 0);
  const auto done = test::run(exe + " --collect --no-plot");
  EXPECT_EQ(done.exit_code, 0) << done.output;
  EXPECT_TRUE(fs::exists(dir.file("out/results.md")));
  // One thing an invocation does: modes do not mix, and cluster options need the cluster.
  EXPECT_EQ(test::run(exe + " --collect --run-index 0").exit_code, 1);
  EXPECT_EQ(test::run(exe + " --partition cpu").exit_code, 1);
}

// --jobs N runs N shard processes side by side and collects their runs into one result.
TEST(Experiment, ToolRunsShardsSideBySideWithJobs)
{
  test::TempDir dir;
  const auto path = writeExperiment(dir, kTwoPoints);
  const std::string out = dir.file("out");
  const auto r = test::run(std::string(PLDM_BIN_DIR) + "/pldm_experiment " + path + " --output " + out +
                           " --jobs 2 --no-plot");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(fs::exists(out + "/logs/shard_0_of_2.log"));
  EXPECT_TRUE(fs::exists(out + "/logs/shard_1_of_2.log"));
  const auto results = nlohmann::json::parse(std::ifstream(out + "/results.json"));
  EXPECT_TRUE(results.at("complete").get<bool>());
  EXPECT_EQ(results.at("points").size(), 2u);
  std::ifstream log(out + "/logs/shard_1_of_2.log");
  const std::string text((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("point 16 seed 5: starting training"), std::string::npos) << "shard 1 trains run 1:\n" << text;
}

TEST(Experiment, APointsMethodOverridesApplyToThatMethodOnly)
{
  test::TempDir dir;
  const std::string points = "  - label: a\n    methods: {pldm: {train: {model: {latent_dim: 8}}, eval: {planner: {num_samples: 40}}}}\n";
  const auto cfg = ExperimentConfig::fromFile(writeExperiment(dir, points));
  const auto r = resolveRun(cfg, 0, 5);
  EXPECT_EQ(r.train.model.latent_dim, 8);
  EXPECT_EQ(r.eval_settings.at("planner").at("num_samples"), 40);
  const std::string other = "  - label: a\n    methods: {gciql: {train: {gciql: {alpha: 0.1}}}}\n";
  EXPECT_THROW(ExperimentConfig::fromFile(writeExperiment(dir, other)), std::exception);
}

TEST(Experiment, ATableShowsEachMethodsPaperNumber)
{
  const auto point = [](double s) {
    return nlohmann::json{{"label", "good"}, {"success_mean", s}, {"success_stderr", 0.01},
                          {"paper", "CRL 89.3, PLDM 97.8 +- 0.7"}};
  };
  const nlohmann::json r = {{"knob", "data"},
                            {"seeds", {1, 2}},
                            {"methods", {{{"name", "pldm"}, {"points", {point(0.9)}}},
                                         {{"name", "crl"}, {"points", {point(0.5)}}},
                                         {{"name", "gcbc"}, {"points", {point(0.4)}}}}}};
  const std::string md = resultsMarkdown(r);
  EXPECT_NE(md.find("| good | pldm | 90.0 ± 1.0 % | 97.8 +- 0.7 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| good | crl | 50.0 ± 1.0 % | 89.3 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| good | gcbc | 40.0 ± 1.0 % | - |"), std::string::npos) << md;
}

TEST(Experiment, PointsThatDifferOnlyInEvaluationShareTheirModel)
{
  test::TempDir dir;
  const auto cfg = ExperimentConfig::fromFile(writeExperiment(
      dir, "  - {label: \"1\", eval: {eval: {replan_every: 1}}}\n  - {label: \"4\", eval: {eval: {replan_every: 4}}}\n"));
  SweepOptions o;
  o.output_dir = dir.file("out");
  std::vector<std::string> lines;
  o.log = [&](const std::string& s) { lines.push_back(s); };
  const auto r = runSweep(cfg, o);
  int trained = 0, reused = 0;
  for (const auto& l : lines)
  {
    trained += l.find("starting training") != std::string::npos;
    reused += l.find("reusing its model") != std::string::npos;
  }
  EXPECT_EQ(trained, 1);
  EXPECT_EQ(reused, 1);
  EXPECT_FALSE(fs::exists(fs::path(o.output_dir) / "4" / "seed5" / "checkpoint.pt"));
  EXPECT_TRUE(fs::exists(fs::path(o.output_dir) / "4" / "seed5" / "eval.json"));
}

TEST(Experiment, AnotherSweepsFinishedRunsAreReusedOnlyWhereTheirConfigsMatch)
{
  test::TempDir dir;
  SweepOptions first;
  first.output_dir = dir.file("first");
  runSweep(ExperimentConfig::fromFile(writeExperiment(dir, "  - {label: \"8\", train: {model: {latent_dim: 8}}}\n")),
           first);
  // A second sweep, with its own folder: point `same` trains what `8` trained and evaluates it the same way; `eval`
  // shares the model but plans with fewer samples; `other` trains another model.
  const auto second = ExperimentConfig::fromFile(writeExperiment(
      dir, "  - {label: same, train: {model: {latent_dim: 8}}}\n"
           "  - {label: eval, train: {model: {latent_dim: 8}}, eval: {planner: {num_samples: 50}}}\n"
           "  - {label: other, train: {model: {latent_dim: 16}}}\n"));
  SweepOptions o;
  o.output_dir = dir.file("second");
  o.reuse_dirs = {first.output_dir};
  std::vector<std::string> lines;
  o.log = [&](const std::string& s) { lines.push_back(s); };
  const auto r = runSweep(second, o);
  ASSERT_TRUE(r.at("complete").get<bool>());
  int trained = 0, reused_model = 0, reused_eval = 0, evaluated = 0;
  for (const auto& l : lines)
  {
    trained += l.find("starting training") != std::string::npos;
    reused_model += l.find("has the same training config") != std::string::npos;
    reused_eval += l.find("evaluation has the same settings") != std::string::npos;
    evaluated += l.find("evaluating") != std::string::npos;
  }
  EXPECT_EQ(trained, 1);       // only `other`
  EXPECT_EQ(reused_model, 1);  // `same`; `eval` then shares it within this sweep
  EXPECT_EQ(reused_eval, 1);   // `same` only: `eval` plans differently and is evaluated anew
  EXPECT_EQ(evaluated, 2);
  const auto a = r.at("points").at(0).at("runs").at(0);
  std::ifstream in(first.output_dir + "/8/seed5/eval.json");
  const auto first_eval = nlohmann::json::parse(in);
  EXPECT_DOUBLE_EQ(a.at("success_rate").get<double>(), first_eval.at("success_rate").get<double>());
  EXPECT_FALSE(fs::exists(dir.file("second") + "/same/seed5/checkpoint.pt"));
  EXPECT_TRUE(fs::exists(dir.file("second") + "/other/seed5/checkpoint.pt"));
  // Nothing is reused without --reuse, and a reuse folder must exist.
  SweepOptions none;
  none.output_dir = dir.file("third");
  none.reuse_dirs = {dir.file("missing")};
  EXPECT_THROW(runSweep(second, none), std::invalid_argument);
}

// The ensemble sweep's K = 5 points differ only in the planner, so a part-sweep trains once and its second point
// keeps an eval.json beside no model. Assembling the full sweep must reuse that evaluation as well.
TEST(Experiment, AnotherSweepsEvaluationOfASharedModelIsReusedToo)
{
  test::TempDir dir;
  const char* points = "  - {label: \"1\", eval: {eval: {replan_every: 1}}}\n  - {label: \"4\", eval: {eval: {replan_every: 4}}}\n";
  SweepOptions first;
  first.output_dir = dir.file("first");
  const auto cfg = ExperimentConfig::fromFile(writeExperiment(dir, points));
  const auto r1 = runSweep(cfg, first);
  ASSERT_FALSE(fs::exists(fs::path(first.output_dir) / "4" / "seed5" / "checkpoint.pt"));
  SweepOptions o;
  o.output_dir = dir.file("second");
  o.reuse_dirs = {first.output_dir};
  std::vector<std::string> lines;
  o.log = [&](const std::string& s) { lines.push_back(s); };
  const auto r2 = runSweep(cfg, o);
  ASSERT_TRUE(r2.at("complete").get<bool>());
  int trained = 0, evaluated = 0, reused_eval = 0, generated = 0;
  for (const auto& l : lines)
  {
    trained += l.find("starting training") != std::string::npos;
    evaluated += l.find("evaluating") != std::string::npos;
    reused_eval += l.find("evaluation has the same settings") != std::string::npos;
    generated += l.find("generating") != std::string::npos;
  }
  EXPECT_EQ(trained, 0);
  EXPECT_EQ(evaluated, 0);
  EXPECT_EQ(reused_eval, 2);
  // Nothing trains, so no dataset is generated either.
  EXPECT_EQ(generated, 0);
  EXPECT_FALSE(fs::exists(fs::path(o.output_dir) / "1" / "dataset.npz"));
  for (int i = 0; i < 2; ++i)
    EXPECT_DOUBLE_EQ(r2.at("points").at(i).at("success_mean").get<double>(),
                     r1.at("points").at(i).at("success_mean").get<double>());
  std::ifstream in(dir.file("second") + "/4/seed5/eval.json");
  EXPECT_EQ(nlohmann::json::parse(in).at("reused_from").get<std::string>(), first.output_dir + "/4/seed5/eval.json");
}

TEST(Experiment, ToolWritesTableAndPlot)
{
  test::TempDir dir;
  const auto path = writeExperiment(dir, "  - {label: \"8\", train: {model: {latent_dim: 8}}}\n");
  const auto dry = test::run(std::string(PLDM_BIN_DIR) + "/pldm_experiment " + path + " --dry-run");
  ASSERT_EQ(dry.exit_code, 0) << dry.output;
  EXPECT_NE(dry.output.find("\"latent_dim\":8"), std::string::npos) << dry.output;
  const auto out = dir.file("out");
  const auto r = test::run(std::string(PLDM_BIN_DIR) + "/pldm_experiment " + path + " --output " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(fs::exists(out + "/results.md"));
  EXPECT_GT(fs::file_size(out + "/tiny_sweep.png"), 1000u);
  const auto bad = test::run(std::string(PLDM_BIN_DIR) + "/pldm_experiment " + dir.file("nope.yaml"));
  EXPECT_NE(bad.exit_code, 0);
}

}  // namespace
}  // namespace eval
}  // namespace pldm
