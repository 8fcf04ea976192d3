#include "server/compare/template_offset.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "client/match/template_matcher.h"
#include "features/template_patch.h"

namespace navmark::server::compare {

namespace {

constexpr int kSide = features::kTemplateSide;
constexpr double kCentre = 15.5;  // a patch's centre, in its pixel coordinates

// A taper that keeps every pixel's weight above zero, so that the mosaic blends overlapping
// patches (each contrast-stretched on its own) without seams.
cv::Mat FeatherWindow() {
  cv::Mat w(kSide, kSide, CV_32F);
  for (int v = 0; v < kSide; ++v) {
    for (int u = 0; u < kSide; ++u) {
      const double x = (u - kCentre) / (kSide / 2.0), y = (v - kCentre) / (kSide / 2.0);
      w.at<float>(v, u) = float((1.05 - x * x) * (1.05 - y * y));
    }
  }
  return w;
}

double Median(std::vector<double> v) {
  const size_t m = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + long(m), v.end());
  double med = v[m];
  if (v.size() % 2 == 0) med = 0.5 * (med + *std::max_element(v.begin(), v.begin() + long(m)));
  return med;
}

}  // namespace

std::optional<TemplateOffset> MeasureTemplateOffset(const PlacedTemplate& a,
                                                    const std::vector<PlacedTemplate>& b,
                                                    const OffsetOptions& o) {
  if (!a.patch || !(a.gsd_m > 0) || !(o.radius_m > 0)) return std::nullopt;
  const client::match::TemplateChannels tc =
      client::match::TemplateChannelsFromPatch(a.patch, o.channels);
  if (tc.flat) return std::nullopt;
  const double g = a.gsd_m;
  const int r = int(std::ceil(o.radius_m / g));
  // The canvas: A's template at its centre with r pixels of search either side, and a margin.
  const int side = kSide + 2 * r + 8;
  const double centre = side / 2.0 - 0.5;
  const Eigen::Vector2d predicted(centre, centre);
  static const cv::Mat kWindow = FeatherWindow();
  // B's mosaic with its templates moved back by `shift` (canvas pixels), and A's match in it.
  const auto match = [&](const Eigen::Vector2d& shift, double min_score,
                         double* score) -> std::optional<Eigen::Vector2d> {
    cv::Mat sum = cv::Mat::zeros(side, side, CV_32F), weight = cv::Mat::zeros(side, side, CV_32F);
    cv::Mat patch, weighted, warped;
    for (const PlacedTemplate& t : b) {
      if (!t.patch || !(t.gsd_m > 0) || t.gsd_m > 2 * g || t.gsd_m < 0.5 * g) continue;
      // B's pixel (u, v) lies at east = t.e + (u - 15.5) gb, north = t.n - (v - 15.5) gb; on
      // the canvas at column centre + (east - a.e) / g, row centre - (north - a.n) / g.
      const double s = t.gsd_m / g;
      const Eigen::Vector2d d = (t.east_north - a.east_north) / g;
      if (std::abs(d.x()) > side || std::abs(d.y()) > side) continue;
      const cv::Matx23d m(s, 0, centre + d.x() - shift.x() - kCentre * s, 0, s,
                          centre - d.y() - shift.y() - kCentre * s);
      cv::Mat(kSide, kSide, CV_8U, const_cast<uint8_t*>(t.patch)).convertTo(patch, CV_32F);
      cv::multiply(patch, kWindow, weighted);
      cv::warpAffine(weighted, warped, m, sum.size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
      sum += warped;
      cv::warpAffine(kWindow, warped, m, sum.size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
      weight += warped;
    }
    cv::Mat valid = weight > 0.02;
    if (cv::countNonZero(valid) == 0) return std::nullopt;
    cv::Mat canvas, grey;
    cv::divide(sum, cv::max(weight, 1e-6), canvas);
    canvas.convertTo(grey, CV_8U);
    cv::Mat grid, support;
    features::ChannelImage(o.channels, grey, valid, 2.0, &grid, &support);
    client::match::TemplateMatchOptions mo;
    mo.radius_px = r;
    mo.min_score = min_score;
    mo.min_valid = o.min_cover;
    const auto res = client::match::MatchTemplates(grid, support, {&tc}, {predicted}, mo);
    if (res.matches.empty()) return std::nullopt;
    *score = res.matches.front().score;
    return Eigen::Vector2d(res.matches.front().grid - predicted);
  };
  double score = 0;
  auto px = match(Eigen::Vector2d::Zero(), o.min_score, &score);
  // A match at the window's edge may lie beyond it: not a measurement.
  if (!px || px->cwiseAbs().maxCoeff() > r - 1) return std::nullopt;
  // The peak's sub-pixel interpolation leans towards whole pixels (a fifth to a third of the
  // fraction, more on broad peaks); measured again with B's mosaic moved back by the estimate,
  // what is left is a small fraction and so is its lean.
  for (int i = 0; i < 2; ++i) {
    double s = 0;
    const auto rest = match(*px, 0, &s);
    if (!rest || rest->cwiseAbs().maxCoeff() > 1) break;
    *px += *rest;
    if (rest->norm() < 0.01) break;
  }
  TemplateOffset out;
  out.north_east = Eigen::Vector2d(-px->y() * g, px->x() * g);
  out.score = score;
  return out;
}

OffsetSummary Summarise(const std::vector<TemplateOffset>& offsets) {
  OffsetSummary s;
  s.matched = int(offsets.size());
  if (offsets.empty()) return s;
  for (int axis = 0; axis < 2; ++axis) {
    std::vector<double> v;
    for (const auto& t : offsets) v.push_back(t.north_east[axis]);
    const double med = Median(v);
    for (double& x : v) x = std::abs(x - med);
    s.north_east[axis] = med;
    s.spread[axis] = 1.4826 * Median(v);
    s.sigma[axis] = 1.2533 * s.spread[axis] / std::sqrt(double(offsets.size()));
  }
  return s;
}

}  // namespace navmark::server::compare
