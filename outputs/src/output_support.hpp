#pragma once
// What the outputs share beyond their interface: their secrets (where they are read from, in
// which order), their static tags (read and checked once, for both outputs alike), and the
// line each writes on stderr when its state changes.
#include <optional>
#include <string>

#include "furrow/outputs/output.hpp"

namespace furrow {
class JsonObject;
}

namespace furrow::outputs::detail {

// A secret of an output (a password, a token), first found of:
//   1. `file` (the section's *_file key), when given;
//   2. $CREDENTIALS_DIRECTORY/`credential`, when that file exists (systemd's LoadCredential=);
//   3. the environment variable `env`, when set and not empty.
// Nothing else, never the config file itself or a command line. A file named but missing,
// unreadable or with an empty first line is an Error naming it and `what`.
std::optional<std::string> read_output_secret(const std::string& file, const std::string& credential, const char* env,
                                              const std::string& what);

// The section's "tags" object (none: empty), every key and value checked; an error names
// WHERE.tags and the key.
StaticTags read_static_tags(const JsonObject& section);

// A secret's text refused in the config file itself ("password", "token"): the error says
// where it goes instead.
void refuse_inline_secret(const JsonObject& section, const char* key, const std::string& instead);

// One line on stderr per change of an output's state: a server refusing every 30 s writes
// its reason once (`now`, when it differs from `logged`), and one line (`recovered`) when it
// takes the output again (`now` empty). `logged` is the output's own, under its lock.
void log_change(const char* output, std::string& logged, const std::string& now, const std::string& recovered = "");

}  // namespace furrow::outputs::detail
