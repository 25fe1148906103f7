// The environment and methods this test binary links, registered before any test runs (the tools call
// pldm::registerBuiltins()).
#include "pldm/envs/registry.h"
#include "pldm/methods/crl/crl.h"
#include "pldm/methods/gcbc/gcbc.h"
#include "pldm/methods/gciql/gciql.h"
#include "pldm/methods/hilp/hilp.h"
#include "pldm/methods/hiql/hiql.h"
#include "pldm/methods/registry.h"

namespace
{
using pldm::methods::registerGcMethod;
const bool kRegistered = (pldm::envs::registerTwoRooms(), pldm::methods::registerPldm(),
                          registerGcMethod(pldm::methods::gcbcSpec()), registerGcMethod(pldm::methods::gciqlSpec()),
                          registerGcMethod(pldm::methods::hiqlSpec()), registerGcMethod(pldm::methods::crlSpec()),
                          registerGcMethod(pldm::methods::hilpSpec()), true);
}  // namespace
