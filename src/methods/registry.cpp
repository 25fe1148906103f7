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

void checkEvalSections(const ConfigNode& root)
{
  for (const auto& name : registry().names())
    if (const auto& m = registry().at(name); m.resolve_eval)
      m.resolve_eval(root);
}

}  // namespace methods
}  // namespace pldm
