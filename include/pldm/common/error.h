#pragma once
/// @file error.h
/// One exception type per kind of problem (a bad config, an unreadable data file, a corrupt checkpoint, ...), so
/// that a caller catches exactly what it handles. `Tag` only tells the types apart; each message names the file
/// or key and the problem.

#include <stdexcept>

namespace pldm
{
template <class Tag, class Base = std::runtime_error>
class Error : public Base
{
public:
  using Base::Base;
};

}  // namespace pldm
