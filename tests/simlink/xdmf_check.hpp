#pragma once
// Checks an XDMF index against its HDF5 file: every DataItem names a dataset that exists, with
// the dimensions the XDMF says (what ParaView would otherwise fail on, or read wrongly).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>
#include <regex>
#include <sstream>
#include <string>

#include "furrow/h5/h5.hpp"

namespace furrow::simlink::test {

// Returns the number of DataItems checked.
inline std::size_t expect_xdmf_matches_h5(const std::filesystem::path& xdmf) {
  std::ifstream in(xdmf);
  EXPECT_TRUE(in) << xdmf;
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::regex item(R"re(<DataItem Dimensions="([0-9 ]+)"[^>]*Format="HDF">([^<:]+):([^<]+)</DataItem>)re");
  std::optional<h5::File> file;
  std::size_t checked = 0;
  for (auto it = std::sregex_iterator(text.begin(), text.end(), item); it != std::sregex_iterator(); ++it) {
    const std::string dims_text = (*it)[1], h5name = (*it)[2], path = (*it)[3];
    if (!file) file.emplace(xdmf.parent_path() / h5name, h5::File::Mode::read_only);
    // Walk the groups to the dataset.
    h5::Group g = file->root();
    std::string rest = path.substr(1);
    for (auto slash = rest.find('/'); slash != std::string::npos; slash = rest.find('/')) {
      const std::string part = rest.substr(0, slash);
      if (!g.exists(part)) {
        ADD_FAILURE() << xdmf << ": " << path << ": no group " << part;
        return checked;
      }
      g = g.open_group(part);
      rest = rest.substr(slash + 1);
    }
    if (!g.exists(rest)) {
      ADD_FAILURE() << xdmf << ": " << path << " is not in " << h5name;
      continue;
    }
    std::ostringstream got;
    const auto dims = g.dims(rest);
    for (std::size_t k = 0; k < dims.size(); ++k) got << (k ? " " : "") << dims[k];
    EXPECT_EQ(got.str(), dims_text) << xdmf << ": " << path;
    ++checked;
  }
  return checked;
}

}  // namespace furrow::simlink::test
