#include "features/template_patch.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <string>

#include "common/number_text.h"

namespace navmark::features {
namespace {
// Templates are stored stretched to this standard deviation about 128: faint ground keeps its
// detail in 8 bits, and only beyond 4 sigma is anything clipped.
constexpr double kStretchSd = 32;
}  // namespace

double TemplateGsd(const TemplateOptions& o, double source_gsd_m) {
  return o.gsd_m > 0 ? o.gsd_m : std::max(source_gsd_m, kDefaultTemplateGsd);
}

common::Status TemplateOptions::Validate() const {
  if (gsd_m != 0 && !(gsd_m >= 0.05 && gsd_m <= 100)) {
    return common::InvalidArgument("template GSD " + common::ExactText(gsd_m) +
                                   " m is outside 0.05-100 m (0: the image's own)");
  }
  const double g = gsd_m > 0 ? gsd_m : kDefaultTemplateGsd;
  if (spacing_m != 0 && !(spacing_m >= g * 4 && spacing_m <= g * 1000)) {
    return common::InvalidArgument("template spacing " + common::ExactText(spacing_m) +
                                   " m must be 4-1000 template pixels (" + common::ExactText(g) +
                                   " m each; 0: 16 of them)");
  }
  if (!(min_structure >= 0) || !std::isfinite(min_structure)) {
    return common::InvalidArgument("the template structure floor must be finite and >= 0");
  }
  return common::OkStatus();
}

common::Status ExtractTemplates(const cv::Mat& grey, const cv::Mat& mask, double source_gsd_m,
                                const TemplateOptions& o, std::vector<cv::KeyPoint>* keypoints,
                                cv::Mat* descriptors) {
  keypoints->clear();
  *descriptors = cv::Mat(0, kTemplateSide * kTemplateSide, CV_8U);
  NAVMARK_RETURN_IF_ERROR(o.Validate());
  if (grey.type() != CV_8UC1) return common::InvalidArgument("templates need an 8-bit grey image");
  const double gsd = TemplateGsd(o, source_gsd_m);
  if (!(source_gsd_m > 0) || source_gsd_m > gsd * 1.5) {
    return common::InvalidArgument("the image's GSD (" + common::ExactText(source_gsd_m) +
                                   " m) is coarser than the template GSD (" +
                                   common::ExactText(gsd) +
                                   " m): choose a template GSD at least as coarse as the image");
  }
  // The block at the template's GSD, to the nearest whole pixel. The keypoints are placed by
  // the scale the resampling took (whole pixels over whole pixels), not the GSDs' ratio: a
  // block whose GSD is a hair off the template's (UTM's scale factor varies over a source)
  // would otherwise drift by up to a pixel across the block. A block that rounds to its own
  // size is taken as it is.
  const double f = source_gsd_m / gsd;  // template pixels per source pixel
  const cv::Size size(int(std::lround(grey.cols * f)), int(std::lround(grey.rows * f)));
  const int half = kTemplateSide / 2;
  if (size.width < kTemplateSide || size.height < kTemplateSide) return common::OkStatus();
  const double sx = double(size.width) / grey.cols, sy = double(size.height) / grey.rows;
  cv::Mat small = grey,
          valid = mask.empty() ? cv::Mat(grey.size(), CV_8U, cv::Scalar(255)) : cv::Mat(mask != 0);
  if (size != grey.size()) {
    cv::resize(grey, small, size, 0, 0, cv::INTER_AREA);
    cv::Mat m;
    cv::resize(valid, m, size, 0, 0, cv::INTER_AREA);
    valid = m == 255;  // wholly valid under the template pixel
  }
  // Structure score at every pixel: smaller eigenvalue of the box-summed tensor, per pixel.
  cv::Mat s;
  small.convertTo(s, CV_32F);
  cv::Mat gx, gy;
  cv::Sobel(s, gx, CV_32F, 1, 0, 3, 1.0 / 8, 0, cv::BORDER_REPLICATE);
  cv::Sobel(s, gy, CV_32F, 0, 1, 3, 1.0 / 8, 0, cv::BORDER_REPLICATE);
  cv::Mat xx = gx.mul(gx), yy = gy.mul(gy), xy = gx.mul(gy);
  const cv::Size box(kTemplateSide, kTemplateSide);
  cv::boxFilter(xx, xx, -1, box, cv::Point(-1, -1), true, cv::BORDER_REPLICATE);
  cv::boxFilter(yy, yy, -1, box, cv::Point(-1, -1), true, cv::BORDER_REPLICATE);
  cv::boxFilter(xy, xy, -1, box, cv::Point(-1, -1), true, cv::BORDER_REPLICATE);
  // A patch [c - half, c + half) must be valid throughout; boxFilter's anchor for an even box
  // is at (half, half), so the score at c describes exactly that patch.
  cv::Mat bad;
  cv::boxFilter(valid == 0, bad, CV_32F, box, cv::Point(-1, -1), false, cv::BORDER_CONSTANT);

  const int cell =
      o.spacing_m > 0 ? std::max(1, int(std::lround(o.spacing_m / gsd))) : kTemplateSide / 2;
  for (int cy = 0; cy < size.height; cy += cell) {
    for (int cx = 0; cx < size.width; cx += cell) {
      float best = -1;
      cv::Point at;
      for (int y = std::max(cy, half); y < std::min(cy + cell, size.height - half + 1); ++y) {
        for (int x = std::max(cx, half); x < std::min(cx + cell, size.width - half + 1); ++x) {
          if (bad.at<float>(y, x) > 0) continue;
          const float a = xx.at<float>(y, x), b = yy.at<float>(y, x), c = xy.at<float>(y, x);
          const float lmin = 0.5f * (a + b) - std::sqrt(0.25f * (a - b) * (a - b) + c * c);
          if (lmin > best) best = lmin, at = {x, y};
        }
      }
      if (best < o.min_structure) continue;
      const cv::Mat patch = small(cv::Rect(at.x - half, at.y - half, kTemplateSide, kTemplateSide));
      cv::Scalar mean, sd;
      cv::meanStdDev(patch, mean, sd);
      cv::Mat row;
      patch.convertTo(row, CV_8U, kStretchSd / std::max(sd[0], 1.0),
                      128 - mean[0] * kStretchSd / std::max(sd[0], 1.0));
      descriptors->push_back(row.reshape(1, 1));
      // The patch's centre lies between template pixels at - 0.5; template pixel i covers
      // source pixels around (i + 0.5) / s - 0.5 (cv::resize's pixel centres).
      keypoints->emplace_back(cv::Point2f(float(at.x / sx - 0.5), float(at.y / sy - 0.5)),
                              float(kTemplateSide / sx), 0.0f, best);
    }
  }
  return common::OkStatus();
}

}  // namespace navmark::features
