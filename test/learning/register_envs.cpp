// The environment and methods this test binary links, registered before any test runs (the tools call
// pldm::registerBuiltins()).
#include "pldm/envs/registry.h"
#include "pldm/methods/registry.h"

namespace
{
const bool kRegistered = (pldm::envs::registerTwoRooms(), pldm::methods::registerPldm(), pldm::methods::registerScripted(), true);
}  // namespace
