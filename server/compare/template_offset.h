// How far one source's templates place the ground from another's, one template at a time:
// a template of source A correlated, by the aircraft's own matcher (client/match/
// template_matcher.h), against the templates of source B around it, mosaicked onto A's
// template grid. The offset is what an aircraft flying A's templates over B's ground (or the
// other way round) would see as a shift of its fixes: one year's orthoimage registered against
// another's, which §3.6.1 estimates per region from a calibration flight and this measures
// from the store alone.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <vector>

#include "features/channel_kind.h"

namespace navmark::server::compare {

// A stored template on a local horizontal plane: its centre (m, east and north of the plane's
// origin), its pixel size (m) and its 32 x 32 north-up bytes.
struct PlacedTemplate {
  Eigen::Vector2d east_north = Eigen::Vector2d::Zero();
  double gsd_m = 0;
  const uint8_t* patch = nullptr;
};

struct OffsetOptions {
  double radius_m = 40;    // the largest offset looked for, per axis
  double min_score = 0.4;  // normalised correlation of a kept match
  double min_cover = 0.9;  // share of A's template B's mosaic must cover
  features::ChannelKind channels = features::ChannelKind::kCfog;
};

struct TemplateOffset {
  Eigen::Vector2d north_east = Eigen::Vector2d::Zero();  // B's position of the ground minus A's, m
  double score = 0;
};

// A's template `a` against `b` (B's templates whose footprints may overlap a's search window;
// their pixel size may differ from a's by up to 2x). Nullopt when A's template has no
// structure, B's templates do not cover it, or no match clears min_score.
std::optional<TemplateOffset> MeasureTemplateOffset(const PlacedTemplate& a,
                                                    const std::vector<PlacedTemplate>& b,
                                                    const OffsetOptions& options = {});

// The offsets of many templates, summarised robustly (one year's trees, shadows and
// re-orthorectified buildings move some templates far more than the registration does).
struct OffsetSummary {
  int matched = 0;
  Eigen::Vector2d north_east = Eigen::Vector2d::Zero();  // the median, per axis
  // 1.4826 x the median absolute deviation, per axis: how much the offset wanders from
  // template to template (the map's local error an aircraft sees change along its track).
  Eigen::Vector2d spread = Eigen::Vector2d::Zero();
  // The median's standard error, 1.2533 x spread / sqrt(matched): a floor, since neighbouring
  // templates' offsets are correlated.
  Eigen::Vector2d sigma = Eigen::Vector2d::Zero();
};
OffsetSummary Summarise(const std::vector<TemplateOffset>& offsets);

}  // namespace navmark::server::compare
