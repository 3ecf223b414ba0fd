#pragma once
#include <stdexcept>
#include <string>

namespace furrow {

// Every user-facing failure: bad input file, bad field, I/O trouble. The message names the
// file, field or line so the operator can fix it without reading code.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace furrow
