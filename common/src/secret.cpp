#include "furrow/common/secret.hpp"

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "furrow/common/error.hpp"

namespace furrow {

std::optional<std::string> read_secret(const std::string& file, const char* env, const std::string& what) {
  if (!file.empty()) {
    std::ifstream in(file);
    if (!in) throw Error(file + ": cannot read " + what);
    std::string s;
    std::getline(in, s);
    while (!s.empty() && (s.back() == '\r' || s.back() == ' ')) s.pop_back();
    if (s.empty()) throw Error(file + ": the first line is empty; it should hold " + what);
    return s;
  }
  if (env)
    if (const char* v = std::getenv(env); v && *v) return std::string(v);
  return std::nullopt;
}

std::optional<std::string> read_credential(const std::string& name, const std::string& what) {
  const char* dir = std::getenv("CREDENTIALS_DIRECTORY");
  if (!dir || !*dir) return std::nullopt;
  const std::filesystem::path file = std::filesystem::path(dir) / name;
  std::error_code ec;
  if (!std::filesystem::exists(file, ec)) return std::nullopt;
  return read_secret(file.string(), nullptr, what);
}

bool equal_in_constant_time(std::string_view a, std::string_view b) {
  // Every byte of the longer is looked at, so the time says nothing of where they differ.
  const std::size_t n = std::max(a.size(), b.size());
  unsigned diff = a.size() == b.size() ? 0u : 1u;
  for (std::size_t i = 0; i < n; ++i) {
    const unsigned char x = i < a.size() ? static_cast<unsigned char>(a[i]) : 0;
    const unsigned char y = i < b.size() ? static_cast<unsigned char>(b[i]) : 0;
    diff |= unsigned(x ^ y);
  }
  return diff == 0;
}

}  // namespace furrow
