// Map templates found in a rectified frame by correlating oriented gradients (CFOG, Ye et al.
// 2019), in two stages as the Mars 2020 Lander Vision System matches (Johnson et al. 2022):
// coarse, one shift of the whole frame common to every template, from the sum of all their
// correlation surfaces over the window the INS prior allows (one FFT correlation, Ye et al.
// §III-C), which holds when each template alone is ambiguous; then fine, each template's own
// peak a few pixels around that shift, which absorbs the prior's rotation, scale and the
// terrain. The pose solver's RANSAC then decides which fine matches agree.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

#include "features/channel_kind.h"
#include "features/oriented_gradients.h"

namespace navmark::client::match {

// A template's channels cropped to its inner part (the border's gradients are the patch's
// edge, not the ground's), mean removed over all channels, scaled to unit norm; interleaved
// (channel fastest) so that a row of the template is one contiguous dot product.
struct TemplateChannels {
  static constexpr int kBorder = 2;
  static constexpr int kInner = 32 - 2 * kBorder;  // 28
  static constexpr int kC = features::kGradientChannels;
  static constexpr int kCoarseC = kC / 2;  // coarse stage: adjacent directions summed
  std::vector<float> fine;                 // kInner x kInner x kC, unit norm
  // At half and quarter resolution, kCoarseC planes of (kInner / s)^2, for the coarse canvas.
  std::vector<float> half, quarter;
  bool flat = true;  // no structure: not matchable
};
// From a template's 32 x 32 bytes (features::ExtractTemplates' descriptor), in the channels of
// `kind` (the frame's must be the same).
TemplateChannels TemplateChannelsFromPatch(
    const uint8_t* patch, features::ChannelKind kind = features::ChannelKind::kCfog);

struct TemplateMatchOptions {
  int radius_px = 20;       // shifts within +- radius of the prediction
  int fine_radius_px = 3;   // fine window around the coarse shift (grown by its scale)
  double min_score = 0.25;  // normalised correlation of a fine match
  double min_valid = 0.9;   // share of a template's window that must be ground (the support)
};

struct TemplateMatch {
  int index = 0;         // into the templates given
  Eigen::Vector2d grid;  // where its centre lies in the grid (pixels)
  double score = 0;      // normalised correlation at the peak
};

struct TemplateMatchResult {
  std::vector<TemplateMatch> matches;
  Eigen::Vector2i shift = Eigen::Vector2i::Zero();  // the coarse shift (grid pixels)
  double peak_ratio = 0;  // coarse peak over the best one 3 px or more away
  int used = 0;           // templates in the coarse correlation
};

// `grid` are the rectified frame's channels (features::ChannelImage, of the templates' kind),
// `support` where they are the image's (features::ChannelImage's `support`, 8-bit);
// a window's correlation is over its support only;
// `predicted[i]` is where the prior puts template i's centre in the grid. A window of a few
// pixels is searched by each template alone; a wider one first by the coarse stage, at half
// or a quarter of the resolution.
TemplateMatchResult MatchTemplates(const cv::Mat& grid, const cv::Mat& support,
                                   const std::vector<const TemplateChannels*>& templates,
                                   const std::vector<Eigen::Vector2d>& predicted,
                                   const TemplateMatchOptions& options);

}  // namespace navmark::client::match
