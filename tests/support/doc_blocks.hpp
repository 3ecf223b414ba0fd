#pragma once
// Tests read the examples in docs/ so that the documentation cannot drift from the code.
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

namespace furrow::testing {

inline std::string source_path(const std::string& rel) { return std::string(FURROW_SOURCE_DIR) + "/" + rel; }

// The body of the fenced block whose info string ends with `tag` (e.g. ```json layout-example).
inline std::string doc_block(const std::string& doc_rel_path, const std::string& tag) {
  std::ifstream in(source_path(doc_rel_path));
  if (!in) throw std::runtime_error("cannot open " + doc_rel_path);
  std::string line, body;
  bool inside = false;
  while (std::getline(in, line)) {
    if (!inside && line.rfind("```", 0) == 0 && line.size() >= tag.size() &&
        line.compare(line.size() - tag.size(), tag.size(), tag) == 0) {
      inside = true;
      continue;
    }
    if (inside) {
      if (line.rfind("```", 0) == 0) return body;
      body += line + "\n";
    }
  }
  throw std::runtime_error(doc_rel_path + ": no block tagged " + tag);
}

}  // namespace furrow::testing
