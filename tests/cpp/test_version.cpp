#include <gtest/gtest.h>

#include <string>

#include "version.h"

TEST(Version, MatchesProject) {
  EXPECT_EQ(std::string(light_transfer::version()), LIGHT_TRANSFER_VERSION);
}
