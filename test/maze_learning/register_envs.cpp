// Every shipped environment and method, registered before any test runs (as the tools do first).
#include "pldm/builtins.h"

namespace
{
const bool kRegistered = (pldm::registerBuiltins(), true);
}  // namespace
