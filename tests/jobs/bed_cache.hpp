#pragma once
// Where the integration tests of this folder cache soil beds: $FURROW_BED_CACHE when set, else
// the build tree's (the fixture SoilBed.BuildTheTestPresetBed fills it), so the test preset's
// bed is settled once for every test and every run.
#include <cstdlib>
#include <filesystem>
#include <string>

namespace furrow::testing {

inline std::string bed_cache() {
  const char* env = std::getenv("FURROW_BED_CACHE");
  const std::string dir = env && *env ? env : FURROW_TEST_BED_CACHE;
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace furrow::testing
