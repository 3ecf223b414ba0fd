// Secrets from systemd's credentials directory (LoadCredential=): the file of that name when
// $CREDENTIALS_DIRECTORY is set and it exists, else nothing; a file there that is empty is an
// error naming it, as a token file is.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>

#include "furrow/common/error.hpp"
#include "furrow/common/secret.hpp"
#include "support/temp_dir.hpp"

namespace furrow::testing {
namespace {

struct CredentialsDirectory {
  explicit CredentialsDirectory(const std::string& dir) { ::setenv("CREDENTIALS_DIRECTORY", dir.c_str(), 1); }
  ~CredentialsDirectory() { ::unsetenv("CREDENTIALS_DIRECTORY"); }
};

TEST(Secret, ACredentialIsTheFirstLineOfItsFileInTheCredentialsDirectory) {
  TempDir dir;
  std::ofstream(dir.file("furrow-api-token")) << "abcdefghijklmnop  \r\nsecond line\n";
  CredentialsDirectory env(dir.path().string());
  EXPECT_EQ(read_credential("furrow-api-token", "the API token"), "abcdefghijklmnop");
}

TEST(Secret, NoCredentialWithoutTheDirectoryOrTheFile) {
  TempDir dir;
  std::ofstream(dir.file("furrow-api-token")) << "abcdefghijklmnop\n";
  ::unsetenv("CREDENTIALS_DIRECTORY");
  EXPECT_FALSE(read_credential("furrow-api-token", "the API token"));
  CredentialsDirectory env(dir.path().string());
  EXPECT_FALSE(read_credential("other-name", "the API token"));
}

TEST(Secret, AnEmptyCredentialIsAnErrorNamingTheFile) {
  TempDir dir;
  std::ofstream(dir.file("furrow-api-token")) << "\n";
  CredentialsDirectory env(dir.path().string());
  try {
    read_credential("furrow-api-token", "the API token");
    FAIL() << "an empty credential was taken";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("furrow-api-token"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace furrow::testing
