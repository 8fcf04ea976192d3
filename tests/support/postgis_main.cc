// main() for integration tests: the PostGIS environment registers itself in postgis_env.cc.
#include <gtest/gtest.h>

#include "support/postgis_env.h"

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  (void)navmark::testing::AdminConnInfo();  // start the server before the first test
  return RUN_ALL_TESTS();
}
