// Template landmarks (DescriptorKind::kTemplate): small north-up patches of the orthoimage at a
// fixed ground sample distance, chosen where the ground has two-dimensional structure (road
// crossings, field corners, buildings), one per cell of a regular grid so that texture-poor
// ground still gets its share. On board they are matched by correlating oriented gradients
// (oriented_gradients.h) after the frame is rectified to the map's geometry, as the Mars 2020
// Lander Vision System matches its map templates (Johnson et al., AIAA SciTech 2022).
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "common/status.h"

namespace navmark::features {

inline constexpr int kTemplateSide = 32;          // pixels; 32 x 32 bytes is the descriptor
inline constexpr double kDefaultTemplateGsd = 4;  // m: about an aircraft camera's pixel at 1.5 km

struct TemplateOptions {
  // Ground sample distance of a template pixel; 0 (ingest's default): the image's own, but
  // no finer than kDefaultTemplateGsd.
  double gsd_m = 0;
  // One template (the most structured) per square cell of this side; 0: half a template
  // (16 template pixels, 64 m at 4 m).
  double spacing_m = 0;
  double min_structure = 1;  // floor of the structure score (see ExtractTemplates)
  common::Status Validate() const;
};

// The template GSD `options` ask for over an image of `source_gsd_m`.
double TemplateGsd(const TemplateOptions& options, double source_gsd_m);

// Templates of one image block. `grey` is 8-bit at `source_gsd_m` (finer than or about
// TemplateGsd), `mask` (8-bit, optional) is non-zero where the image is valid; a template
// lies wholly inside valid pixels. Each keypoint is a template's centre in `grey`'s pixel
// coordinates (centres at integers), its size the template's side in those pixels, angle 0,
// response the structure score: the smaller eigenvalue of the patch's gradient structure
// tensor, per pixel, in (grey levels / px)^2 (Shi and Tomasi 1994), which is large only where
// a patch can be located in both directions. Row i of `descriptors` (CV_8U, 1024 columns) is
// the patch, contrast-stretched to mean 128 and standard deviation 32.
common::Status ExtractTemplates(const cv::Mat& grey, const cv::Mat& mask, double source_gsd_m,
                                const TemplateOptions& options,
                                std::vector<cv::KeyPoint>* keypoints, cv::Mat* descriptors);

}  // namespace navmark::features
