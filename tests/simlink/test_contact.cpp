#include <gtest/gtest.h>
TEST(Dummy, Ok) {}
