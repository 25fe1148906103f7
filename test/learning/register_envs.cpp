// The environment and method this test binary links, registered before any test runs (the tools call
// pldm::registerBuiltins()).
#include "pldm/envs/registry.h"
#include "pldm/methods/registry.h"

namespace
{
const bool kRegistered = (pldm::envs::registerTwoRooms(), pldm::methods::registerPldm(), true);
}  // namespace
