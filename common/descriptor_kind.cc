#include "common/descriptor_kind.h"

#include <algorithm>
#include <cctype>

namespace navmark::common {

const std::vector<DescriptorKindInfo>& AllDescriptorKinds() {
  static const std::vector<DescriptorKindInfo> kinds = {
      {DescriptorKind::kBrisk, "brisk", 64, true},
      {DescriptorKind::kOrb, "orb", 32, true},
      {DescriptorKind::kAkaze, "akaze", 61, true},
      {DescriptorKind::kSift, "sift", 128 * 4, false},
      {DescriptorKind::kTemplate, "template", 32 * 32, false},
  };
  return kinds;
}

const DescriptorKindInfo& Info(DescriptorKind kind) {
  for (const auto& k : AllDescriptorKinds()) {
    if (k.kind == kind) return k;
  }
  return AllDescriptorKinds().front();  // unreachable for valid enum values
}

std::string_view Name(DescriptorKind kind) { return Info(kind).name; }

StatusOr<DescriptorKind> ParseDescriptorKind(std::string_view name) {
  std::string lower(name);
  std::transform(lower.begin(), lower.end(), lower.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  for (const auto& k : AllDescriptorKinds()) {
    if (k.name == lower) return k.kind;
  }
  if (lower == "surf") {
    return InvalidArgument(
        "SURF is not available: it lives in OpenCV's non-free xfeatures2d module, which "
        "Debian's OpenCV does not build. Use brisk, orb, akaze, sift or template.");
  }
  return InvalidArgument("unknown descriptor kind '" + std::string(name) +
                         "': choose one of brisk, orb, akaze, sift, template");
}

StatusOr<DescriptorKind> DescriptorKindFromId(int id) {
  for (const auto& k : AllDescriptorKinds()) {
    if (static_cast<int>(k.kind) == id) return k.kind;
  }
  return InvalidArgument("unknown descriptor kind id " + std::to_string(id));
}

}  // namespace navmark::common
