// The descriptor kinds the store holds, with their byte size and distance. The ids match the
// `descriptor_kinds` table and navmark.v1.DescriptorKind.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "common/status.h"

namespace navmark::common {

// kTemplate is not a keypoint descriptor: a 32 x 32 north-up grey patch of the orthoimage at a
// fixed ground sample distance, matched on board by correlation of oriented gradients
// (features/template_patch.h).
enum class DescriptorKind : int16_t { kBrisk = 1, kOrb = 2, kAkaze = 3, kSift = 4, kTemplate = 5 };

struct DescriptorKindInfo {
  DescriptorKind kind;
  std::string_view name;  // lower case, as on the command line and in the database
  int bytes;              // bytes per descriptor
  bool binary;            // Hamming distance when true, L2 over float32 or correlation otherwise
};

const DescriptorKindInfo& Info(DescriptorKind kind);
const std::vector<DescriptorKindInfo>& AllDescriptorKinds();
// Parses "brisk", "ORB", ...; SURF gets an explanation of why it is not available.
StatusOr<DescriptorKind> ParseDescriptorKind(std::string_view name);
StatusOr<DescriptorKind> DescriptorKindFromId(int id);
std::string_view Name(DescriptorKind kind);

}  // namespace navmark::common
