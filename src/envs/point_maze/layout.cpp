#include "pldm/envs/point_maze/layout.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <set>
#include <unordered_set>

namespace pldm
{
namespace env
{
namespace
{
std::vector<std::string> split(const std::string& s, char sep)
{
  std::vector<std::string> out(1);
  for (char c : s)
  {
    if (c == sep)
      out.emplace_back();
    else
      out.back().push_back(c);
  }
  return out;
}

std::string trim(const std::string& s)
{
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos)
    return "";
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}
}  // namespace

MazeLayout MazeLayout::parse(const std::string& raw)
{
  const std::string text = trim(raw);
  if (text.empty())
    throw LayoutError("maze layout: empty string");
  const bool is_key = text.find('\\') != std::string::npos;
  const bool is_compact = text.find('/') != std::string::npos;
  if (is_key && is_compact)
    throw LayoutError(fmt::format("maze layout '{}': mixes '\\' (key) and '/' (compact) row separators", text));
  std::vector<std::string> rows = split(text, is_compact ? '/' : '\\');
  if (is_compact)
  {
    // Compact strings omit the wall border: add it back.
    const size_t w = rows.front().size() + 2;
    for (auto& r : rows)
      r = "#" + r + "#";
    rows.insert(rows.begin(), std::string(w, '#'));
    rows.emplace_back(w, '#');
  }
  try
  {
    return fromRows(rows);
  }
  catch (const LayoutError& e)
  {
    throw LayoutError(fmt::format("maze layout '{}': {}", text, e.what()));
  }
}

MazeLayout MazeLayout::fromRows(const std::vector<std::string>& rows, bool require_connected)
{
  if (rows.size() < 3)
    throw LayoutError(fmt::format("{} rows; a layout needs at least 3 (border + interior)", rows.size()));
  MazeLayout m;
  m.rows_ = static_cast<int>(rows.size());
  m.cols_ = static_cast<int>(rows.front().size());
  if (m.cols_ < 3)
    throw LayoutError(fmt::format("{} columns; a layout needs at least 3", m.cols_));
  for (int i = 0; i < m.rows_; ++i)
  {
    if (static_cast<int>(rows[i].size()) != m.cols_)
      throw LayoutError(fmt::format("row {} has {} cells, row 0 has {} (rows must have equal length)", i,
                                    rows[i].size(), m.cols_));
    for (int j = 0; j < m.cols_; ++j)
    {
      const char c = rows[i][j];
      if (c != '#' && c != 'O')
        throw LayoutError(fmt::format("bad character '{}' at row {}, column {} (only '#' wall and 'O' open)", c, i, j));
      const bool border = i == 0 || j == 0 || i == m.rows_ - 1 || j == m.cols_ - 1;
      if (border && c != '#')
        throw LayoutError(fmt::format("open border cell at row {}, column {} (the border must be walls)", i, j));
      m.cells_.push_back(c);
    }
  }
  if (m.numOpen() == 0)
    throw LayoutError("no open cell");
  if (const auto far = require_connected ? m.unreachableCell() : std::nullopt)
  {
    const Cell from = m.openCells().front();
    throw LayoutError(fmt::format("open cells are not 4-connected: the open cell at row {}, column {} cannot be "
                                  "reached from the one at row {}, column {}", far->i, far->j, from.i, from.j));
  }
  return m;
}

std::vector<Cell> MazeLayout::openCells() const
{
  std::vector<Cell> out;
  for (int i = 0; i < rows_; ++i)
    for (int j = 0; j < cols_; ++j)
      if (isOpen(i, j))
        out.push_back({i, j});
  return out;
}

int MazeLayout::numOpen() const
{
  return static_cast<int>(std::count(cells_.begin(), cells_.end(), 'O'));
}

std::string MazeLayout::key() const
{
  std::string s;
  for (int i = 0; i < rows_; ++i)
  {
    if (i)
      s += '\\';
    s += row(i);
  }
  return s;
}

std::string MazeLayout::compact() const
{
  // One interior row joins to a string without '/', which parse() reads as a key (one row, too short): no
  // interior-only string of it reads back, so its compact form is its key. Every layout with >= 2 interior rows
  // keeps its '/' form unchanged (the strings in configs and messages).
  if (rows_ == 3)
    return key();
  std::string s;
  for (int i = 1; i + 1 < rows_; ++i)
  {
    if (i > 1)
      s += '/';
    s += row(i).substr(1, cols_ - 2);
  }
  return s;
}

std::vector<int> MazeLayout::bfsDistances(const Cell& from) const
{
  std::vector<int> dist(cells_.size(), -1);
  if (!inside(from.i, from.j) || isWall(from.i, from.j))
    return dist;
  std::deque<Cell> q{from};
  dist[from.i * cols_ + from.j] = 0;
  const int di[4] = {1, -1, 0, 0}, dj[4] = {0, 0, 1, -1};
  while (!q.empty())
  {
    const Cell c = q.front();
    q.pop_front();
    for (int k = 0; k < 4; ++k)
    {
      const int ni = c.i + di[k], nj = c.j + dj[k];
      if (!inside(ni, nj) || isWall(ni, nj) || dist[ni * cols_ + nj] >= 0)
        continue;
      dist[ni * cols_ + nj] = dist[c.i * cols_ + c.j] + 1;
      q.push_back({ni, nj});
    }
  }
  return dist;
}

int MazeLayout::blockDistance(const Cell& a, const Cell& b) const
{
  if (!inside(b.i, b.j))
    return -1;
  return bfsDistances(a)[b.i * cols_ + b.j];
}

std::optional<Cell> MazeLayout::unreachableCell() const
{
  const auto open = openCells();
  if (open.empty())
    return std::nullopt;
  const auto d = bfsDistances(open.front());
  const auto far = std::find_if(open.begin(), open.end(), [&](const Cell& c) { return d[c.i * cols_ + c.j] < 0; });
  return far == open.end() ? std::nullopt : std::optional<Cell>(*far);
}

bool MazeLayout::connected() const
{
  return numOpen() > 0 && !unreachableCell();
}

int MazeLayout::longestShortestPath() const
{
  int best = 0;
  for (const Cell& a : openCells())
    for (int v : bfsDistances(a))
      best = std::max(best, v);
  return best;
}

int editDistance(const MazeLayout& a, const MazeLayout& b)
{
  // Classic two-row Levenshtein (unit insert / delete / substitute costs), as python `editdistance` computes it.
  const std::string s = a.key(), t = b.key();
  std::vector<int> prev(t.size() + 1), cur(t.size() + 1);
  for (size_t j = 0; j <= t.size(); ++j)
    prev[j] = static_cast<int>(j);
  for (size_t i = 1; i <= s.size(); ++i)
  {
    cur[0] = static_cast<int>(i);
    for (size_t j = 1; j <= t.size(); ++j)
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (s[i - 1] == t[j - 1] ? 0 : 1)});
    std::swap(prev, cur);
  }
  return prev[t.size()];
}

int minEditDistance(const MazeLayout& layout, const std::vector<MazeLayout>& train)
{
  if (train.empty())
    throw std::invalid_argument("minEditDistance: the training layout set is empty");
  int best = std::numeric_limits<int>::max();
  for (const auto& t : train)
    best = std::min(best, editDistance(layout, t));
  return best;
}

// ------------------------------------------------------------------------------------------------------------
LayoutGeneratorConfig LayoutGeneratorConfig::fromConfig(const ConfigNode& n)
{
  LayoutGeneratorConfig c;
  c.interior = static_cast<int>(n.getInt("interior", c.interior, 1, 16));
  c.open_probability = n.getDouble("open_probability", c.open_probability, 0.0, 1.0);
  c.crowding_passes = static_cast<int>(n.getInt("crowding_passes", c.crowding_passes, 0, 100));
  c.max_open_neighbours = static_cast<int>(n.getInt("max_open_neighbours", c.max_open_neighbours, 0, 8));
  c.min_open_fraction = n.getDouble("min_open_fraction", c.min_open_fraction, 0.0, 1.0);
  c.max_open_fraction = n.getDouble("max_open_fraction", c.max_open_fraction, 0.0, 1.0);
  if (c.min_open_fraction > c.max_open_fraction)
    n.fail("min_open_fraction", fmt::format("= {} must not exceed max_open_fraction = {}", c.min_open_fraction,
                                            c.max_open_fraction));
  c.max_path_len = static_cast<int>(n.getInt("max_path_len", c.max_path_len, 1, 1000));
  c.max_attempts = static_cast<int>(n.getInt("max_attempts", c.max_attempts, 1, 1000000000));
  return c;
}

nlohmann::json LayoutGeneratorConfig::toJson() const
{
  return {{"interior", interior},
          {"open_probability", open_probability},
          {"crowding_passes", crowding_passes},
          {"max_open_neighbours", max_open_neighbours},
          {"min_open_fraction", min_open_fraction},
          {"max_open_fraction", max_open_fraction},
          {"max_path_len", max_path_len},
          {"max_attempts", max_attempts}};
}

namespace
{
/// One draw of the reference's random grid (before the rejection tests); border included.
std::vector<std::string> drawGrid(const LayoutGeneratorConfig& cfg, Rng& rng)
{
  const int n = cfg.interior + 2;
  std::vector<std::string> g(n, std::string(n, '#'));
  for (int i = 1; i <= cfg.interior; ++i)
    for (int j = 1; j <= cfg.interior; ++j)
      g[i][j] = rng.uniform() < cfg.open_probability ? 'O' : '#';
  // Crowding passes, in place and row-major: open cells with too many open 8-neighbours become walls, which
  // breaks up big open areas (with the default 6 only the central cells can trigger).
  for (int pass = 0; pass < cfg.crowding_passes; ++pass)
    for (int i = 1; i <= cfg.interior; ++i)
      for (int j = 1; j <= cfg.interior; ++j)
      {
        if (g[i][j] != 'O')
          continue;
        int open = 0;
        for (int di = -1; di <= 1; ++di)
          for (int dj = -1; dj <= 1; ++dj)
            if ((di || dj) && g[i + di][j + dj] == 'O')
              ++open;
        if (open > cfg.max_open_neighbours)
          g[i][j] = '#';
      }
  return g;
}
}  // namespace

MazeLayout generateLayout(const LayoutGeneratorConfig& cfg, Rng& rng, const std::vector<MazeLayout>& exclude)
{
  std::unordered_set<std::string> excluded;
  for (const auto& e : exclude)
    excluded.insert(e.key());
  const int total = cfg.interior * cfg.interior;
  for (int attempt = 0; attempt < cfg.max_attempts; ++attempt)
  {
    const auto grid = drawGrid(cfg, rng);
    int open = 0;
    for (const auto& r : grid)
      open += static_cast<int>(std::count(r.begin(), r.end(), 'O'));
    const double frac = static_cast<double>(open) / total;
    if (open == 0 || frac < cfg.min_open_fraction - 1e-12 || frac > cfg.max_open_fraction + 1e-12)
      continue;
    const MazeLayout m = MazeLayout::fromRows(grid, /*require_connected=*/false);
    if (excluded.count(m.key()) || !m.connected() || m.longestShortestPath() >= cfg.max_path_len)
      continue;
    return m;
  }
  throw std::runtime_error(fmt::format("generateLayout: no layout met the constraints in {} attempts (interior {}, "
                                       "open fraction [{}, {}], max_path_len {}, {} excluded)",
                                       cfg.max_attempts, cfg.interior, cfg.min_open_fraction, cfg.max_open_fraction,
                                       cfg.max_path_len, exclude.size()));
}

std::vector<MazeLayout> generateLayouts(const LayoutGeneratorConfig& cfg, int n, Rng& rng,
                                        const std::vector<MazeLayout>& exclude)
{
  std::vector<MazeLayout> out;
  std::vector<MazeLayout> ex = exclude;
  for (int k = 0; k < n; ++k)
  {
    out.push_back(generateLayout(cfg, rng, ex));
    ex.push_back(out.back());
  }
  return out;
}

std::vector<MazeLayout> loadLayoutFile(const std::string& path)
{
  YAML::Node root;
  try
  {
    root = YAML::LoadFile(path);
  }
  catch (const std::exception& e)
  {
    throw ConfigError(fmt::format("{}: cannot read the layout file: {}", path, e.what()));
  }
  if (!root.IsMap())
    throw ConfigError(fmt::format("{}: a layout file is a mapping with a `layouts` list", path));
  // ConfigNode's getters do not read lists, so the key check is done here: a typo is an error, never ignored.
  for (const auto& kv : root)
  {
    if (!kv.first.IsScalar())  // a complex key (`? [a]: b`) cannot be converted to a string
      throw ConfigError(fmt::format("{}: unknown non-scalar key (allowed: layouts, name, source, description)", path));
    const std::string k = kv.first.Scalar();
    if (k != "layouts" && k != "name" && k != "source" && k != "description")
      throw ConfigError(fmt::format("{}: unknown key `{}` (allowed: layouts, name, source, description)", path, k));
  }
  const YAML::Node list = root["layouts"];
  if (!list)
    throw ConfigError(fmt::format("{}: layouts is missing (a list of layout strings)", path));
  if (!list.IsSequence() || list.size() == 0)
    throw ConfigError(fmt::format("{}: layouts must be a non-empty list of layout strings", path));
  std::vector<MazeLayout> out;
  std::set<std::string> seen;
  for (size_t k = 0; k < list.size(); ++k)
  {
    try
    {
      out.push_back(MazeLayout::parse(list[k].as<std::string>()));
    }
    catch (const std::exception& e)
    {
      throw LayoutError(fmt::format("{}: layouts[{}]: {}", path, k, e.what()));
    }
    if (!seen.insert(out.back().key()).second)
      throw LayoutError(fmt::format("{}: layouts[{}] = '{}' is a duplicate", path, k, out.back().compact()));
  }
  return out;
}

Eigen::Vector2d cellCentre(const Cell& c)
{
  return {c.i + 1.0 - kBodyOffset, c.j + 1.0 - kBodyOffset};
}

Cell cellOf(const Eigen::Vector2d& q)
{
  // Cell i spans world [i + 0.5, i + 1.5).
  return {static_cast<int>(std::floor(q.x() + kBodyOffset - 0.5)), static_cast<int>(std::floor(q.y() + kBodyOffset - 0.5))};
}

// ------------------------------------------------------------------------------------------------------------
TrialGeneratorConfig TrialGeneratorConfig::fromConfig(const ConfigNode& n)
{
  TrialGeneratorConfig c;
  c.candidates = static_cast<int>(n.getInt("candidates", c.candidates, 1, 10000000));
  c.min_dmin = static_cast<int>(n.getInt("min_dmin", c.min_dmin, 1, 100));
  c.max_dmin = static_cast<int>(n.getInt("max_dmin", c.max_dmin, 1, 100));
  if (c.min_dmin > c.max_dmin)
    n.fail("min_dmin", fmt::format("= {} must not exceed max_dmin = {}", c.min_dmin, c.max_dmin));
  c.layouts_per_group = static_cast<int>(n.getInt("layouts_per_group", c.layouts_per_group, 1, 10000));
  c.trials_per_layout = static_cast<int>(n.getInt("trials_per_layout", c.trials_per_layout, 1, 10000));
  c.min_block_distance = static_cast<int>(n.getInt("min_block_distance", c.min_block_distance, 0, 100));
  c.goal_attempts = static_cast<int>(n.getInt("goal_attempts", c.goal_attempts, 1, 1000000));
  c.include_train = n.getBool("include_train", c.include_train);
  c.goal_margin = n.getDouble("goal_margin", c.goal_margin, 0.0, 0.49);
  return c;
}

nlohmann::json TrialGeneratorConfig::toJson() const
{
  return {{"candidates", candidates},
          {"min_dmin", min_dmin},
          {"max_dmin", max_dmin},
          {"layouts_per_group", layouts_per_group},
          {"trials_per_layout", trials_per_layout},
          {"min_block_distance", min_block_distance},
          {"goal_attempts", goal_attempts},
          {"include_train", include_train},
          {"goal_margin", goal_margin}};
}

namespace
{
/// Start = centre of a random open cell; goal = uniform point (with margin) in a cell >= min_block_distance away,
/// drawn up to goal_attempts times, then the last draw is kept (as the reference does).
MazeTrial sampleTrial(const MazeLayout& m, const TrialGeneratorConfig& cfg, Rng& rng)
{
  const auto open = m.openCells();
  const Cell s = open[rng.uniformInt(0, static_cast<int64_t>(open.size()) - 1)];
  const auto dist = m.bfsDistances(s);
  Cell g = s;
  for (int a = 0; a < cfg.goal_attempts; ++a)
  {
    g = open[rng.uniformInt(0, static_cast<int64_t>(open.size()) - 1)];
    if (dist[g.i * m.cols() + g.j] >= cfg.min_block_distance)
      break;
  }
  MazeTrial t;
  t.layout = m.key();
  t.start = cellCentre(s);
  const double half = 0.5 - cfg.goal_margin;
  // y is drawn before x: the order GCC has always used for these two arguments, sequenced
  // so that every compiler draws alike (C++ leaves the order of arguments unspecified).
  const double dy = rng.uniform(-half, half);
  t.goal = cellCentre(g) + Eigen::Vector2d(rng.uniform(-half, half), dy);
  t.block_distance = dist[g.i * m.cols() + g.j];
  return t;
}
}  // namespace

std::vector<MazeTrial> generateTrials(const std::vector<MazeLayout>& layouts, const std::vector<MazeLayout>& train,
                                      const TrialGeneratorConfig& cfg, const std::string& group, Rng& rng)
{
  std::vector<MazeTrial> out;
  for (const auto& m : layouts)
  {
    const int d = train.empty() ? 0 : minEditDistance(m, train);
    for (int k = 0; k < cfg.trials_per_layout; ++k)
    {
      MazeTrial t = sampleTrial(m, cfg, rng);
      t.ood_distance = d;
      t.group = group;
      out.push_back(t);
    }
  }
  return out;
}

std::vector<MazeTrial> generateOodTrials(const std::vector<MazeLayout>& train, const TrialGeneratorConfig& cfg,
                                         const LayoutGeneratorConfig& gen, Rng& rng)
{
  if (train.empty())
    throw std::invalid_argument("generateOodTrials: the training layout set is empty");
  // Candidates exclude the training layouts (D_min >= 1 by construction) and repeat no layout.
  const auto candidates = generateLayouts(gen, cfg.candidates, rng, train);
  std::vector<MazeTrial> out;
  if (cfg.include_train)
  {
    auto t = generateTrials(train, train, cfg, "train", rng);
    out.insert(out.end(), t.begin(), t.end());
  }
  for (int d = cfg.min_dmin; d <= cfg.max_dmin; ++d)
  {
    std::vector<MazeLayout> group;
    for (const auto& c : candidates)
      if (static_cast<int>(group.size()) < cfg.layouts_per_group && minEditDistance(c, train) == d)
        group.push_back(c);
    if (static_cast<int>(group.size()) < cfg.layouts_per_group)
      throw std::runtime_error(fmt::format("generateOodTrials: only {} of {} candidate layouts have D_min = {} "
                                           "(need {}); raise `candidates`",
                                           group.size(), cfg.candidates, d, cfg.layouts_per_group));
    auto t = generateTrials(group, train, cfg, fmt::format("dmin_{}", d), rng);
    out.insert(out.end(), t.begin(), t.end());
  }
  return out;
}

nlohmann::json trialsToJson(const std::vector<MazeTrial>& trials)
{
  nlohmann::json arr = nlohmann::json::array();
  for (const auto& t : trials)
    arr.push_back({{"layout", t.layout},
                   {"start", {t.start.x(), t.start.y()}},
                   {"goal", {t.goal.x(), t.goal.y()}},
                   {"block_distance", t.block_distance},
                   {"ood_distance", t.ood_distance},
                   {"group", t.group}});
  return arr;
}

std::vector<MazeTrial> trialsFromJson(const nlohmann::json& j)
{
  if (!j.is_array())
    throw std::invalid_argument("maze trials: expected a JSON array");
  std::vector<MazeTrial> out;
  for (size_t k = 0; k < j.size(); ++k)
  {
    const auto& e = j[k];
    try
    {
      MazeTrial t;
      const MazeLayout layout = MazeLayout::parse(e.at("layout").get<std::string>());
      t.layout = layout.key();
      t.start = {e.at("start").at(0).get<double>(), e.at("start").at(1).get<double>()};
      t.goal = {e.at("goal").at(0).get<double>(), e.at("goal").at(1).get<double>()};
      // A start or goal in a wall (a file in another cell convention, say) would only lower the score silently.
      for (const auto& [what, q] : {std::pair<const char*, Eigen::Vector2d>{"start", t.start}, {"goal", t.goal}})
      {
        const bool near = q.allFinite() && q.cwiseAbs().maxCoeff() < 1e6;  // before any cast to a cell index
        const Cell c = near ? cellOf(q) : Cell{-1, -1};
        if (!layout.inside(c.i, c.j))
          throw std::invalid_argument(fmt::format("the {} ({}, {}) is outside the {} x {} maze", what, q.x(), q.y(),
                                                  layout.rows(), layout.cols()));
        if (layout.isWall(c.i, c.j))
          throw std::invalid_argument(fmt::format("the {} ({}, {}) is in the wall cell ({}, {})", what, q.x(), q.y(),
                                                  c.i, c.j));
      }
      t.block_distance = e.value("block_distance", 0);
      t.ood_distance = e.value("ood_distance", 0);
      t.group = e.value("group", std::string());
      out.push_back(t);
    }
    catch (const std::exception& ex)
    {
      throw std::invalid_argument(fmt::format("maze trials[{}]: {}", k, ex.what()));
    }
  }
  return out;
}

}  // namespace env
}  // namespace pldm
