#include "pldm/methods/registry.h"

namespace pldm
{
namespace methods
{
MethodRegistry& registry()
{
  static MethodRegistry r("method");
  return r;
}

}  // namespace methods
}  // namespace pldm
