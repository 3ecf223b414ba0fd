#pragma once
// The comparison's own errors; web/ maps them to HTTP statuses (NotFound: 404), the terminal
// prints them.
#include "furrow/common/error.hpp"

namespace furrow::comparison {

// What was asked for is not in the store: no runs or simulation at a depth, no such soil model
// or sweep. The message says what is missing and, where it helps, what there is.
class NotFound : public Error {
 public:
  using Error::Error;
};

}  // namespace furrow::comparison
