#pragma once
/// @file builtins.h
/// The shipped environments and methods, registered in one call (library pldm_builtins). Tools and ROS nodes call
/// it first; a program of its own may register more entries beside them (envs/registry.h, methods/registry.h).

namespace pldm
{
/// Registers every shipped environment and method; idempotent.
void registerBuiltins();
}  // namespace pldm
