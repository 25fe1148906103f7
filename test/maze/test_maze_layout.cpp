// Layouts: parsing and every malformed input, the generator's constraints, D_min on known pairs, the shipped
// layout files and the OOD trial generator.

#include "pldm/envs/point_maze/layout.h"
#include "pldm/envs/point_maze/trials.h"
#include "test_util.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <set>

namespace pldm
{
namespace env
{
namespace
{
std::string layoutError(const std::string& s)
{
  try
  {
    MazeLayout::parse(s);
  }
  catch (const LayoutError& e)
  {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(MazeLayout, ParsesCompactAndKeyFormsIdentically)
{
  const auto a = MazeLayout::parse("####/#OOO/OO#O/#O#O");
  const auto b = MazeLayout::parse("######\\######\\##OOO#\\#OO#O#\\##O#O#\\######");
  EXPECT_EQ(a.key(), b.key());
  EXPECT_EQ(a.key(), "######\\######\\##OOO#\\#OO#O#\\##O#O#\\######");
  EXPECT_EQ(a.compact(), "####/#OOO/OO#O/#O#O");
  EXPECT_EQ(a.rows(), 6);
  EXPECT_EQ(a.cols(), 6);
  EXPECT_EQ(a.numOpen(), 8);
  EXPECT_TRUE(a.isOpen(2, 2));
  EXPECT_TRUE(a.isWall(1, 1));
}

TEST(MazeLayout, RejectsMalformedLayoutsWithAClearMessage)
{
  EXPECT_NE(layoutError("").find("empty"), std::string::npos);
  EXPECT_NE(layoutError("####/#OXO/OO#O/#O#O").find("bad character 'X'"), std::string::npos);
  EXPECT_NE(layoutError("####/#OOO/OO#/#O#O").find("row 3 has"), std::string::npos);
  EXPECT_NE(layoutError("######\\OOOOO#\\######").find("open border cell at row 1, column 0"), std::string::npos);
  EXPECT_NE(layoutError("####/####/####/####").find("no open cell"), std::string::npos);
  EXPECT_NE(layoutError("OO##/####/##OO/####").find("not 4-connected"), std::string::npos);
  EXPECT_NE(layoutError("OO##/####/##OO/####").find("the open cell at row 3, column 3 cannot be reached from the one "
                                                    "at row 1, column 1"), std::string::npos)
      << layoutError("OO##/####/##OO/####");
  EXPECT_NE(layoutError("####/#OOO\\OO#O/#O#O").find("mixes"), std::string::npos);
  EXPECT_NE(layoutError("O").find("at least 3"), std::string::npos);
  // Diagonal neighbours do not connect.
  EXPECT_NE(layoutError("O###/#O##/####/####").find("not 4-connected"), std::string::npos);
}

// A single interior row joins to a string without '/', which parse() reads as a (one-row) key and refuses: before
// the fix compact() gave "O" for `###\#O#\###`. Every layout with an interior of up to 3 x 3 cells round-trips;
// layouts with two or more interior rows keep their '/' strings.
TEST(MazeLayout, CompactOfASingleInteriorRowParsesBack)
{
  const auto one = MazeLayout::parse("###\\#O#\\###");
  EXPECT_EQ(layoutError(one.compact()), "") << one.compact();
  EXPECT_EQ(MazeLayout::parse(one.compact()), one) << one.compact();
  EXPECT_EQ(MazeLayout::parse("#####\\#OOO#\\#####").compact(), "#####\\#OOO#\\#####");
  EXPECT_EQ(MazeLayout::parse("#O/OO").compact(), "#O/OO");
  int checked = 0;
  for (int h = 1; h <= 3; ++h)
    for (int w = 1; w <= 3; ++w)
      for (int bits = 0; bits < (1 << (h * w)); ++bits)
      {
        std::vector<std::string> rows(h + 2, std::string(w + 2, '#'));
        for (int k = 0; k < h * w; ++k)
          rows[1 + k / w][1 + k % w] = (bits >> k) & 1 ? 'O' : '#';
        std::string key = rows[0];
        for (int i = 1; i < h + 2; ++i)
          key += "\\" + rows[i];
        if (!layoutError(key).empty())
          continue;  // no open cell, or not connected
        const auto m = MazeLayout::parse(key);
        ASSERT_EQ(layoutError(m.compact()), "") << key << " -> " << m.compact();
        ASSERT_EQ(MazeLayout::parse(m.compact()), m) << key << " -> " << m.compact();
        if (h > 1)
        {
          EXPECT_EQ(m.compact().find('\\'), std::string::npos) << m.compact();
        }
        ++checked;
      }
  EXPECT_GT(checked, 100);
}

TEST(MazeLayout, BfsDistancesAndLongestPath)
{
  // Map 0: ##OOO# / #OO#O# / ##O#O#; the path (3,1) -> (3,2) -> (2,2) -> (2,3) -> (2,4) -> (3,4) -> (4,4) is the longest.
  const auto m = MazeLayout::parse("####/#OOO/OO#O/#O#O");
  EXPECT_EQ(m.blockDistance({3, 1}, {4, 4}), 6);
  EXPECT_EQ(m.blockDistance({4, 2}, {4, 4}), 6);
  EXPECT_EQ(m.blockDistance({2, 2}, {2, 2}), 0);
  EXPECT_EQ(m.blockDistance({2, 2}, {1, 1}), -1);  // a wall
  EXPECT_EQ(m.longestShortestPath(), 6);
  EXPECT_TRUE(m.connected());
}

TEST(MazeLayout, EditDistanceOnKnownPairs)
{
  const auto a = MazeLayout::parse("####/#OOO/OO#O/#O#O");
  EXPECT_EQ(editDistance(a, a), 0);
  EXPECT_EQ(editDistance(a, MazeLayout::parse("####/#OOO/OOOO/#O#O")), 1);  // one cell opened
  EXPECT_EQ(editDistance(a, MazeLayout::parse("#O##/#OOO/OOOO/#O#O")), 2);
  // Levenshtein is not the Hamming distance: shifting "#O#O" to "O#O#" flips 4 cells but costs one deletion and
  // one insertion on the key string (the reference's editdistance.eval).
  const auto s1 = MazeLayout::parse("#O#O/OOOO/OOOO/OOOO"), s2 = MazeLayout::parse("O#O#/OOOO/OOOO/OOOO");
  EXPECT_EQ(editDistance(s1, s2), 2);
  EXPECT_EQ(editDistance(s1, s2), editDistance(s2, s1));
  EXPECT_EQ(minEditDistance(s2, {a, s1}), 2);
  EXPECT_EQ(minEditDistance(a, {s1, a}), 0);
  EXPECT_THROW(minEditDistance(a, {}), std::invalid_argument);
}

TEST(MazeLayout, GeneratorMeetsTheReferenceConstraints)
{
  LayoutGeneratorConfig cfg;
  Rng rng(7);
  const auto train = loadLayoutFile(test::source("config/point_maze/layouts/train_5.yaml"));
  const auto ls = generateLayouts(cfg, 300, rng, train);
  std::set<std::string> keys;
  std::set<int> open_counts;
  for (const auto& m : ls)
  {
    ASSERT_GE(m.numOpen(), 8) << m.compact();
    ASSERT_LE(m.numOpen(), 12) << m.compact();
    ASSERT_TRUE(m.connected()) << m.compact();
    ASSERT_LE(m.longestShortestPath(), 7) << m.compact();
    ASSERT_GE(minEditDistance(m, train), 1) << m.compact();
    keys.insert(m.key());
    open_counts.insert(m.numOpen());
  }
  EXPECT_EQ(keys.size(), ls.size());   // all distinct
  EXPECT_GE(open_counts.size(), 4u);   // not degenerate
  Rng again(7);
  EXPECT_EQ(generateLayouts(cfg, 300, again, train).back().key(), ls.back().key());  // seeded
  // An unsatisfiable request fails with a message instead of looping.
  LayoutGeneratorConfig impossible = cfg;
  impossible.max_path_len = 1;
  impossible.max_attempts = 1000;
  EXPECT_THROW(generateLayout(impossible, rng), std::runtime_error);
}

TEST(MazeLayout, ShippedLayoutFilesMatchTheReference)
{
  const auto t5 = loadLayoutFile(test::source("config/point_maze/layouts/train_5.yaml"));
  const auto t10 = loadLayoutFile(test::source("config/point_maze/layouts/train_10.yaml"));
  const auto t20 = loadLayoutFile(test::source("config/point_maze/layouts/train_20.yaml"));
  const auto t40 = loadLayoutFile(test::source("config/point_maze/layouts/train_40.yaml"));
  const auto e40 = loadLayoutFile(test::source("config/point_maze/layouts/eval_40.yaml"));
  ASSERT_EQ(t5.size(), 5u);
  ASSERT_EQ(t10.size(), 10u);
  ASSERT_EQ(t20.size(), 20u);
  ASSERT_EQ(t40.size(), 40u);
  ASSERT_EQ(e40.size(), 40u);
  EXPECT_EQ(t5[0].compact(), "####/#OOO/OO#O/#O#O");  // section 5.3, map 0
  EXPECT_EQ(t5[4].compact(), "##OO/##O#/#OOO/#OO#");
  EXPECT_EQ(e40[0].compact(), "#O##/OOOO/OO#O/OO#O");
  EXPECT_EQ(e40[39].compact(), "###O/O#OO/OOO#/O#O#");
  for (size_t k = 0; k < 20; ++k)
  {
    EXPECT_EQ(t40[k].key(), t20[k].key());  // the smaller sets are prefixes of the 40-map list
    if (k < 10)
    {
      EXPECT_EQ(t40[k].key(), t10[k].key());
    }
    if (k < 5)
    {
      EXPECT_EQ(t40[k].key(), t5[k].key());
    }
  }
  // Every shipped layout satisfies the generator's constraints, and no held-out layout is a training layout.
  for (const auto* set : {&t40, &e40})
    for (const auto& m : *set)
    {
      EXPECT_GE(m.numOpen(), 8) << m.compact();
      EXPECT_LE(m.numOpen(), 12) << m.compact();
      EXPECT_LE(m.longestShortestPath(), 7) << m.compact();
    }
  for (const auto& m : e40)
    EXPECT_GE(minEditDistance(m, t40), 1) << m.compact();
}

TEST(MazeLayout, LayoutFileErrorsNameTheEntry)
{
  test::TempDir dir;
  auto write = [&](const std::string& text) {
    const std::string p = dir.file("l.yaml");
    std::ofstream(p) << text;
    return p;
  };
  auto err = [&](const std::string& text) {
    try
    {
      loadLayoutFile(write(text));
    }
    catch (const std::exception& e)
    {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(err("layouts: [\"####/#OOO/OO#O/#O#O\", \"####/#OOO/OO#O/#O#O\"]\n").find("layouts[1]"), std::string::npos);
  EXPECT_NE(err("layouts: [\"####/#OOO/OO#O/#O#O\", \"##/##\"]\n").find("layouts[1]"), std::string::npos);
  EXPECT_NE(err("layouts: []\n").find("non-empty"), std::string::npos);
  EXPECT_NE(err("name: x\n").find("layouts"), std::string::npos);
  EXPECT_NE(err("layouts: [\"####/#OOO/OO#O/#O#O\"]\nlayout_count: 3\n").find("layout_count"), std::string::npos);
}

// A top-level complex key (`? [a, b]`) is an unknown key: before the fix its conversion to a string threw
// YAML::TypedBadConversion out of loadLayoutFile.
TEST(MazeLayout, LayoutFileWithAComplexKeyIsAConfigError)
{
  test::TempDir dir;
  const std::string p = dir.file("complex.yaml");
  std::ofstream(p) << "layouts: [\"####/#OOO/OO#O/#O#O\"]\n? [a, b]\n: c\n";
  EXPECT_THROW(loadLayoutFile(p), ConfigError);
  const std::string msg = test::errorOf<ConfigError>([&] { loadLayoutFile(p); });
  EXPECT_NE(msg.find(p + ": unknown non-scalar key"), std::string::npos) << msg;
}

// A trials JSON that is no object, or whose header fields have the wrong type: before the fix j.value() threw
// nlohmann's type_error out of loadTrialSet.
TEST(MazeLayout, TrialsJsonThatIsNotAnObjectOrHasAStringSeedIsAConfigError)
{
  test::TempDir dir;
  const std::string list = dir.file("list.json");
  std::ofstream(list) << "[1]\n";
  EXPECT_THROW(loadTrialSet(list), ConfigError);
  std::string msg = test::errorOf<ConfigError>([&] { loadTrialSet(list); });
  EXPECT_NE(msg.find(list + ": a trials JSON needs a `trials` list"), std::string::npos) << msg;

  const std::string seed = dir.file("seed.json");
  std::ofstream(seed) << R"({"seed": "x", "trials": []})" << "\n";
  EXPECT_THROW(loadTrialSet(seed), ConfigError);
  msg = test::errorOf<ConfigError>([&] { loadTrialSet(seed); });
  EXPECT_NE(msg.find(seed + ": bad trials file header"), std::string::npos) << msg;

  const std::string mode = dir.file("mode.json");
  std::ofstream(mode) << R"({"mode": 3, "trials": []})" << "\n";
  EXPECT_THROW(loadTrialSet(mode), ConfigError);
  msg = test::errorOf<ConfigError>([&] { loadTrialSet(mode); });
  EXPECT_NE(msg.find(mode + ": bad trials file header"), std::string::npos) << msg;
}

// Trial settings no candidate set can satisfy (one candidate layout, two wanted per D_min group) are the trial
// config's fault: a ConfigError naming the file, not the generator's plain std::runtime_error as before the fix.
TEST(MazeLayout, UnsatisfiableTrialConfigIsAConfigErrorNamingTheFile)
{
  test::TempDir dir;
  const std::string p = dir.file("few.yaml");
  std::ofstream(p) << "mode: ood\ntrain_layouts: " << test::source("config/point_maze/layouts/train_5.yaml")
                   << "\ntrials: {candidates: 1, layouts_per_group: 2, min_dmin: 1, max_dmin: 1, include_train: false}\n";
  EXPECT_THROW(trialsFromConfigFile(p), ConfigError);
  const std::string msg = test::errorOf<ConfigError>([&] { trialsFromConfigFile(p); });
  EXPECT_NE(msg.find(p + ": cannot generate its trials: "), std::string::npos) << msg;
  EXPECT_NE(msg.find("D_min = 1 (need 2)"), std::string::npos) << msg;
}

// Golden draws: the goals of trials on one layout, seed 5 (the goal jitter draws two numbers per goal). A change in
// their order fails here on any compiler.
TEST(MazeLayout, TrialGoalDrawsArePinned)
{
  const auto layout = MazeLayout::parse("####/#OOO/OO#O/#O#O");
  const auto set = trialsOnLayout(layout, {}, 2, 5);
  ASSERT_EQ(set.trials.size(), 2u);
  const double golden[2][2] = {{3.7505128539165575, 1.6963248215413862}, {2.9866480620936744, 3.7248076723287071}};
  for (int t = 0; t < 2; ++t)
    for (int k = 0; k < 2; ++k)
      EXPECT_DOUBLE_EQ(set.trials[t].goal[k], golden[t][k])
          << "trial " << t << " axis " << k << ": " << fmt::format("{:.17g}", set.trials[t].goal[k]);
}

TEST(MazeLayout, CoordinatesKeepTheD4rlOffset)
{
  // Cell (i, j) spans qpos [i - 0.7, i + 0.3): its true centre is (i - 0.2, j - 0.2).
  EXPECT_NEAR(cellCentre({2, 3}).x(), 1.8, 1e-12);
  EXPECT_NEAR(cellCentre({2, 3}).y(), 2.8, 1e-12);
  EXPECT_EQ(cellOf({2.0, 3.0}).i, 2);
  EXPECT_EQ(cellOf({2.29, 2.31}).j, 3);
  EXPECT_EQ(cellOf({1.29, 0.0}).i, 1);
  EXPECT_EQ(cellOf({1.31, 0.0}).i, 2);
}

TEST(MazeLayout, OodTrialsFormGroupsByDmin)
{
  const auto train = loadLayoutFile(test::source("config/point_maze/layouts/train_5.yaml"));
  TrialGeneratorConfig cfg;
  Rng rng(0);
  const auto trials = generateOodTrials(train, cfg, LayoutGeneratorConfig{}, rng);
  ASSERT_EQ(trials.size(), static_cast<size_t>((5 + 8 * 5) * 4));  // train group + D_min 1..8, 5 layouts x 4 trials
  std::map<std::string, std::set<std::string>> layouts_of;
  for (const auto& t : trials)
  {
    const auto m = MazeLayout::parse(t.layout);
    layouts_of[t.group].insert(t.layout);
    EXPECT_EQ(minEditDistance(m, train), t.ood_distance);
    EXPECT_EQ(t.group, t.ood_distance == 0 ? std::string("train") : "dmin_" + std::to_string(t.ood_distance));
    const Cell s = cellOf(t.start), g = cellOf(t.goal);
    ASSERT_TRUE(m.isOpen(s.i, s.j));
    ASSERT_TRUE(m.isOpen(g.i, g.j));
    EXPECT_NEAR(t.start.x(), cellCentre(s).x(), 1e-12);
    EXPECT_LE(std::abs(t.goal.x() - cellCentre(g).x()), 0.25 + 1e-12);
    EXPECT_EQ(m.blockDistance(s, g), t.block_distance);
  }
  EXPECT_EQ(layouts_of.size(), 9u);
  for (int d = 1; d <= 8; ++d)
    EXPECT_EQ(layouts_of["dmin_" + std::to_string(d)].size(), 5u);
  // Most goals are >= 5 cells away (the reference keeps the 10th draw when none is).
  int far = 0;
  for (const auto& t : trials)
    far += t.block_distance >= 5;
  EXPECT_GT(far, static_cast<int>(trials.size()) / 3);
  // JSON round trip.
  const auto back = trialsFromJson(trialsToJson(trials));
  ASSERT_EQ(back.size(), trials.size());
  EXPECT_EQ(back[17].layout, trials[17].layout);
  EXPECT_EQ(back[17].goal, trials[17].goal);
  EXPECT_THROW(trialsFromJson(nlohmann::json::parse(R"([{"layout": "bad"}])")), std::invalid_argument);
  // A start in a wall or a goal outside the maze is refused, naming the trial and the cell.
  auto wrong = trialsToJson(trials);
  Cell wall{0, 0};  // the border is wall
  wrong[17]["start"] = {cellCentre(wall).x(), cellCentre(wall).y()};
  const auto in_wall = test::errorOf([&] { trialsFromJson(wrong); });
  EXPECT_NE(in_wall.find("maze trials[17]: the start"), std::string::npos) << in_wall;
  EXPECT_NE(in_wall.find("is in the wall cell (0, 0)"), std::string::npos) << in_wall;
  wrong = trialsToJson(trials);
  wrong[3]["goal"] = {40.0, 2.0};
  const auto outside = test::errorOf([&] { trialsFromJson(wrong); });
  EXPECT_NE(outside.find("maze trials[3]: the goal (40, 2) is outside the"), std::string::npos) << outside;
  // Too few candidates for a group is an error naming D_min.
  TrialGeneratorConfig few = cfg;
  few.candidates = 10;
  Rng r2(0);
  try
  {
    generateOodTrials(train, few, LayoutGeneratorConfig{}, r2);
    FAIL() << "expected an error";
  }
  catch (const std::runtime_error& e)
  {
    EXPECT_NE(std::string(e.what()).find("D_min"), std::string::npos);
  }
}

}  // namespace env
}  // namespace pldm
