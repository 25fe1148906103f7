#pragma once
/// @file env.h
/// Two-Rooms: a point mass in a 65x65 px world split by a wall with one door (docs/reference_implementation.md section 1).
/// Coordinates are pixels: x = image column, y = image row (y grows downward), pixel centres at integers.

#include "pldm/common/config.h"
#include "pldm/common/params.h"
#include "pldm/common/rng.h"
#include "pldm/env/env.h"

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace pldm
{
namespace env
{
/// Fixed layout of the Two-Rooms world. Defaults are the paper's (reference `fix_wall: true` layout).
struct TwoRoomsGeometry
{
  TwoRoomsGeometry() { params().defaults(*this); }
  // Declared, with defaults, ranges and docs, in params().
  int img_size;
  int border_wall_loc;
  int wall_x;
  int wall_width;
  int door_y;
  int door_space;
  double dot_std;

  static const Params<TwoRoomsGeometry>& params();

  double borderLow() const { return border_wall_loc - 1; }
  double borderHigh() const { return img_size - border_wall_loc; }
  double wallLeft() const { return wall_x - wall_width / 2; }
  double wallRight() const { return wall_x + wall_width / 2; }
  double doorBottom() const { return door_y - door_space; }
  double doorTop() const { return door_y + door_space; }

  /// Reads `node` (keys as the member names), validating every bound.
  static TwoRoomsGeometry fromConfig(const ConfigNode& node);
  nlohmann::json toJson() const;
  /// Inverse of toJson(); missing keys keep their defaults. Validates the result.
  static TwoRoomsGeometry fromJson(const nlohmann::json& j);
  /// Throws ConfigError if the layout is inconsistent (wall outside the borders, door outside the wall...).
  void validate(const std::string& source = "two_rooms geometry") const;
};

/// The layout a Two-Rooms checkpoint was trained on, from its resolved config's `geometry` (the default layout for
/// checkpoints that do not record one).
TwoRoomsGeometry trainedGeometry(const nlohmann::json& checkpoint_config);

/// How a move that hits a wall is resolved.
enum class CollisionModel
{
  /// The reference evaluation env (`DotWall`): stop at the contact point, plus N(0, 0.5^2) jitter whose normal
  /// component points away from the wall, clamped to the room with a 0.3 px push-off.
  kSlide,
  /// The reference data generator (`WallDataset`): a blocked move is rejected and the agent stays put.
  kReject,
};
CollisionModel collisionModelFromString(const std::string& s);
std::string toString(CollisionModel m);

/// One Two-Rooms transition under the slide model. `rng` supplies the contact jitter.
/// Fix vs. the reference: a purely vertical (or horizontal) move that touches a wall line has an undefined
/// slope there and gave NaN positions; the contact point is computed parametrically instead.
Eigen::Vector2d stepSlide(const TwoRoomsGeometry& g, const Eigen::Vector2d& p, const Eigen::Vector2d& a, Rng& rng);
/// One Two-Rooms transition under the reject model (deterministic).
Eigen::Vector2d stepReject(const TwoRoomsGeometry& g, const Eigen::Vector2d& p, const Eigen::Vector2d& a);
/// True iff the move p -> p + a is blocked under the reject model.
bool moveBlocked(const TwoRoomsGeometry& g, const Eigen::Vector2d& p, const Eigen::Vector2d& a);

/// Renders one observation: channel 0 = agent dot, channel 1 = walls; `out` holds 2*img_size^2 bytes.
void renderObservation(const TwoRoomsGeometry& g, const Eigen::Vector2d& p, uint8_t* out);
/// Renders only the agent channel (img_size^2 bytes). Pixels further than 5 sigma from p are 0.
void renderDot(const TwoRoomsGeometry& g, const Eigen::Vector2d& p, uint8_t* out);
/// The static wall channel (img_size^2 bytes, 255 = wall).
std::vector<uint8_t> renderWalls(const TwoRoomsGeometry& g);

/// Which room a point is in: -1 left of the wall, +1 right of it, 0 inside the wall slab.
int roomOf(const TwoRoomsGeometry& g, double x);

/// Evaluation start/goal sampling ("levels" of the reference). Seeded, unlike the reference's global RNG.
struct EpisodeSpec
{
  Eigen::Vector2d start;
  Eigen::Vector2d goal;
};
/// "medium": start and goal in opposite rooms, 2 sigma from every wall; "easy": both within a few steps of the
/// door (reference `DotWall._generate_start_and_target`). `easy_span_steps` is the easy level's n_steps.
EpisodeSpec sampleEpisode(const TwoRoomsGeometry& g, const std::string& level, Rng& rng, int easy_span_steps = 16,
                          double step_mean = 1.0);

/// Batched Two-Rooms environment implementing Env.
class TwoRoomsEnv : public Env
{
public:
  TwoRoomsEnv(const TwoRoomsGeometry& geometry, int num_envs, CollisionModel collision, uint64_t seed);

  std::string name() const override { return "two_rooms"; }
  int numEnvs() const override { return num_envs_; }
  int stateDim() const override { return 2; }
  int actionDim() const override { return 2; }
  ObservationSpec observationSpec() const override;
  void reset(const BatchMatrix& states) override;
  void step(const BatchMatrix& actions) override;
  const BatchMatrix& states() const override { return positions_; }
  void render(uint8_t* out) const override;

  const TwoRoomsGeometry& geometry() const { return geometry_; }
  CollisionModel collisionModel() const { return collision_; }

private:
  TwoRoomsGeometry geometry_;
  int num_envs_;
  CollisionModel collision_;
  Rng rng_;
  BatchMatrix positions_;
  std::vector<uint8_t> walls_;
};

}  // namespace env
}  // namespace pldm
