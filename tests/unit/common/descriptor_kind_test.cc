#include "common/descriptor_kind.h"

#include <gtest/gtest.h>

#include "navmark/v1/common.pb.h"

namespace navmark::common {
namespace {

TEST(DescriptorKind, ParsesNamesCaseInsensitively) {
  EXPECT_EQ(*ParseDescriptorKind("BRISK"), DescriptorKind::kBrisk);
  EXPECT_EQ(*ParseDescriptorKind("sift"), DescriptorKind::kSift);
  EXPECT_EQ(Info(DescriptorKind::kBrisk).bytes, 64);
  EXPECT_EQ(Info(DescriptorKind::kOrb).bytes, 32);
  EXPECT_EQ(Info(DescriptorKind::kSift).bytes, 512);
  EXPECT_FALSE(Info(DescriptorKind::kSift).binary);
}

TEST(DescriptorKind, SurfExplainsWhyNot) {
  auto s = ParseDescriptorKind("SURF");
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("non-free"), std::string::npos);
  auto u = ParseDescriptorKind("freak");
  ASSERT_FALSE(u.ok());
  EXPECT_NE(u.status().message().find("brisk, orb, akaze, sift"), std::string::npos);
}

TEST(DescriptorKind, IdsMatchTheWireEnum) {
  EXPECT_EQ(static_cast<int>(DescriptorKind::kBrisk), v1::DESCRIPTOR_KIND_BRISK);
  EXPECT_EQ(static_cast<int>(DescriptorKind::kOrb), v1::DESCRIPTOR_KIND_ORB);
  EXPECT_EQ(static_cast<int>(DescriptorKind::kAkaze), v1::DESCRIPTOR_KIND_AKAZE);
  EXPECT_EQ(static_cast<int>(DescriptorKind::kSift), v1::DESCRIPTOR_KIND_SIFT);
  for (const auto& k : AllDescriptorKinds()) {
    EXPECT_TRUE(v1::DescriptorKind_IsValid(static_cast<int>(k.kind))) << k.name;
  }
}

}  // namespace
}  // namespace navmark::common
