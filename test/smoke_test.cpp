#include <gtest/gtest.h>
#include "skewmag/skewmag.h"
TEST(Smoke, Version) { EXPECT_EQ(skewmag_version(), SKEWMAG_VERSION_NUMBER); }
