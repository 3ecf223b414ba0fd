#pragma once
#include <string>

#include "furrow/common/error.hpp"

namespace furrow {

// A failure a caller's request made (a bad field, a run that is not open), with the HTTP
// status that says so (400, 404, 409, 503): the HTTP layer answers it with the message. Thrown
// below the HTTP layer (the field logger), which knows nothing of web/.
class RequestError : public Error {
 public:
  RequestError(int status, const std::string& what) : Error(what), status_(status) {}
  int status() const { return status_; }

 private:
  int status_;
};

}  // namespace furrow
