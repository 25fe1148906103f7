// The shipped environments and methods, one line each (mujoco_mpc's task list).

#include "pldm/builtins.h"

#include "pldm/envs/registry.h"
#include "pldm/methods/registry.h"

namespace pldm
{
void registerBuiltins()
{
  envs::registerTwoRooms();
  envs::registerPointMaze();
  methods::registerPldm();
  methods::registerGcbc();
  methods::registerGciql();
  methods::registerHiql();
  methods::registerCrl();
  methods::registerHilp();
}

}  // namespace pldm
