// The shipped environments and methods, one line each (mujoco_mpc's task list).

#include "pldm/builtins.h"

#include "pldm/envs/registry.h"
#include "pldm/methods/crl/crl.h"
#include "pldm/methods/gcbc/gcbc.h"
#include "pldm/methods/gciql/gciql.h"
#include "pldm/methods/hilp/hilp.h"
#include "pldm/methods/hiql/hiql.h"
#include "pldm/methods/registry.h"

namespace pldm
{
void registerBuiltins()
{
  envs::registerTwoRooms();
  envs::registerPointMaze();
  envs::registerAntUMaze();
  methods::registerPldm();
  methods::registerScripted();
  methods::registerGcMethod(methods::gcbcSpec());
  methods::registerGcMethod(methods::gciqlSpec());
  methods::registerGcMethod(methods::hiqlSpec());
  methods::registerGcMethod(methods::crlSpec());
  methods::registerGcMethod(methods::hilpSpec());
}

}  // namespace pldm
