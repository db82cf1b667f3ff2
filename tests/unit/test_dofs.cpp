#include "host/model/dofs.h"

#include <gtest/gtest.h>

TEST(Dofs, CanonicalNamesAndLookup) {
  EXPECT_EQ(hs::kNumDofs, 26);
  EXPECT_EQ(hs::findDof("index_mcp_flex"), 0);
  EXPECT_EQ(hs::findDof("thumb_ip_flex"), 19);
  EXPECT_EQ(hs::findDof("tz"), 25);
  EXPECT_EQ(hs::findDof("nonsense"), -1);
}
