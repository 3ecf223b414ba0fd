#pragma once
// Secrets (API tokens) come from a file or the environment, never from a command line, where
// every user of the machine reads them in `ps`. One reader for the daemon, its clients and the
// outputs, and one comparison that takes the same time wherever the first difference is.
#include <optional>
#include <string>
#include <string_view>

namespace furrow {

// The first line of `file` (trailing CR and spaces dropped) if `file` is not empty, else the
// environment variable `env` if set and not empty, else nothing. Throws furrow::Error naming
// the file and `what` ("the API token (http.token_file)") when the file cannot be read or
// its first line is empty.
std::optional<std::string> read_secret(const std::string& file, const char* env, const std::string& what);

// A credential systemd passed to the service (LoadCredential=ID): the first line of
// $CREDENTIALS_DIRECTORY/`name` when the variable is set and that file exists, else nothing.
// Throws like read_secret when the file is there but unreadable or its first line empty.
std::optional<std::string> read_credential(const std::string& name, const std::string& what);

// Compares all of both strings whatever they hold (the length is not secret).
bool equal_in_constant_time(std::string_view a, std::string_view b);

}  // namespace furrow
