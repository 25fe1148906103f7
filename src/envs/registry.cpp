#include "pldm/envs/registry.h"

namespace pldm
{
namespace envs
{
EnvRegistry& registry()
{
  static EnvRegistry r("environment");
  return r;
}

}  // namespace envs
}  // namespace pldm
