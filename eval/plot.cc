#include "eval/plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace navmark::eval {
namespace {
const cv::Scalar kBlack(0, 0, 0), kGrid(225, 225, 225), kWhite(255, 255, 255);
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;

std::string TickText(double v, double step) {
  char buf[32];
  const int decimals = step >= 1 ? 0 : std::min(6, int(std::ceil(-std::log10(step))));
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, std::abs(v) < step * 1e-6 ? 0.0 : v);
  return buf;
}
}  // namespace

cv::Scalar RunColor(int i) {
  static const cv::Scalar p[] = {{180, 119, 31},  {14, 127, 255}, {44, 160, 44},   {40, 39, 214},
                                 {189, 103, 148}, {75, 86, 140},  {194, 119, 227}, {127, 127, 127}};
  return p[i % 8];
}

cv::Scalar Viridis(double t) {
  static cv::Mat lut = [] {
    cv::Mat ramp(1, 256, CV_8U);
    for (int i = 0; i < 256; ++i) ramp.at<uint8_t>(i) = uint8_t(i);
    cv::Mat out;
    cv::applyColorMap(ramp, out, cv::COLORMAP_VIRIDIS);
    return out;
  }();
  const int i = std::clamp(int(std::lround(t * 255)), 0, 255);
  const cv::Vec3b c = lut.at<cv::Vec3b>(0, i);
  return {double(c[0]), double(c[1]), double(c[2])};
}

std::vector<double> NiceTicks(double lo, double hi, int n) {
  std::vector<double> t;
  if (!(hi > lo)) return {lo};
  const double raw = (hi - lo) / std::max(1, n);
  const double mag = std::pow(10, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    if (m * mag >= raw) {
      step = m * mag;
      break;
    }
  }
  for (double v = std::ceil(lo / step) * step; v <= hi + step * 1e-9; v += step) t.push_back(v);
  return t;
}

Canvas::Canvas(int width, int height, const std::string& title)
    : img_(height, width, CV_8UC3, kWhite) {
  int base = 0;
  const cv::Size s = cv::getTextSize(title, kFont, 0.7, 2, &base);
  cv::putText(img_, title, {(width - s.width) / 2, 28}, kFont, 0.7, kBlack, 2, cv::LINE_AA);
}

cv::Point2d Canvas::Axes::ToPixel(double x, double y) const {
  const double fx = (x - x0) / (x1 - x0), fy = (y - y0) / (y1 - y0);
  return {area.x + fx * area.width, area.y + (1 - fy) * area.height};
}

Canvas::Axes Canvas::AddAxes(cv::Rect area, double x0, double x1, double y0, double y1,
                             const std::string& xlabel, const std::string& ylabel, bool ticks,
                             bool x_ticks) {
  if (!(x1 > x0)) x1 = x0 + 1;
  if (!(y1 > y0)) y1 = y0 + 1;
  Axes a{area, x0, x1, y0, y1};
  if (ticks) {
    const auto xt = NiceTicks(x0, x1), yt = NiceTicks(y0, y1, 5);
    const double xs = xt.size() > 1 ? xt[1] - xt[0] : 1, ys = yt.size() > 1 ? yt[1] - yt[0] : 1;
    for (double v : xt) {
      if (!x_ticks) break;
      const cv::Point2d p = a.ToPixel(v, y0);
      cv::line(img_, {int(p.x), area.y}, {int(p.x), area.y + area.height}, kGrid, 1);
      Text({int(p.x) - 12, area.y + area.height + 16}, TickText(v, xs), 0.4);
    }
    for (double v : yt) {
      const cv::Point2d p = a.ToPixel(x0, v);
      cv::line(img_, {area.x, int(p.y)}, {area.x + area.width, int(p.y)}, kGrid, 1);
      const std::string s = TickText(v, ys);
      Text({area.x - 8 - 8 * int(s.size()), int(p.y) + 4}, s, 0.4);
    }
  }
  cv::rectangle(img_, area, kBlack, 1);
  if (!xlabel.empty()) {
    Text({area.x + area.width / 2 - 4 * int(xlabel.size()),
          area.y + area.height + (ticks ? 34 : 18)},
         xlabel, 0.45);
  }
  if (!ylabel.empty()) Text({area.x, area.y - 6}, ylabel, 0.45);
  return a;
}

void Canvas::Polyline(const Axes& a, const std::vector<double>& x, const std::vector<double>& y,
                      cv::Scalar color, int thickness) {
  std::vector<cv::Point> pts;
  for (size_t i = 0; i < x.size() && i < y.size(); ++i) {
    if (!std::isfinite(x[i]) || !std::isfinite(y[i])) continue;
    const cv::Point2d p = a.ToPixel(x[i], y[i]);
    pts.emplace_back(int(std::lround(p.x * 16)), int(std::lround(p.y * 16)));
  }
  if (pts.size() < 2) return;
  cv::Mat roi = img_;
  cv::polylines(roi, pts, false, color, thickness, cv::LINE_AA, 4);
}

void Canvas::Points(const Axes& a, const std::vector<double>& x, const std::vector<double>& y,
                    cv::Scalar color, int radius) {
  for (size_t i = 0; i < x.size() && i < y.size(); ++i) {
    if (!std::isfinite(x[i]) || !std::isfinite(y[i])) continue;
    const cv::Point2d p = a.ToPixel(x[i], y[i]);
    if (!a.area.contains(cv::Point(int(p.x), int(p.y)))) continue;
    cv::circle(img_, {int(std::lround(p.x)), int(std::lround(p.y))}, radius, color, cv::FILLED,
               cv::LINE_AA);
  }
}

void Canvas::FillRect(const Axes& a, double x0, double y0, double x1, double y1, cv::Scalar color) {
  const cv::Point2d p0 = a.ToPixel(x0, y1), p1 = a.ToPixel(x1, y0);
  cv::Rect r(cv::Point(int(std::floor(p0.x)), int(std::floor(p0.y))),
             cv::Point(int(std::ceil(p1.x)), int(std::ceil(p1.y))));
  r &= a.area;
  if (r.area() > 0) img_(r).setTo(color);
}

void Canvas::RectOutline(const Axes& a, double x0, double y0, double x1, double y1,
                         cv::Scalar color) {
  const cv::Point2d p0 = a.ToPixel(x0, y1), p1 = a.ToPixel(x1, y0);
  cv::rectangle(img_, cv::Point(int(p0.x), int(p0.y)), cv::Point(int(p1.x), int(p1.y)), color, 1);
}

void Canvas::Text(cv::Point at, const std::string& s, double scale, cv::Scalar color) {
  cv::putText(img_, s, at, kFont, scale, color, 1, cv::LINE_AA);
}

void Canvas::ColorBar(cv::Rect area, double lo, double hi, const std::string& label) {
  for (int y = 0; y < area.height; ++y) {
    const double t = 1 - double(y) / std::max(1, area.height - 1);
    cv::line(img_, {area.x, area.y + y}, {area.x + area.width, area.y + y}, Viridis(t), 1);
  }
  cv::rectangle(img_, area, kBlack, 1);
  const auto ticks = NiceTicks(lo, hi, 5);
  const double step = ticks.size() > 1 ? ticks[1] - ticks[0] : 1;
  for (double v : ticks) {
    const int y = area.y + int((1 - (v - lo) / std::max(1e-300, hi - lo)) * (area.height - 1));
    cv::line(img_, {area.x + area.width, y}, {area.x + area.width + 4, y}, kBlack, 1);
    Text({area.x + area.width + 7, y + 4}, TickText(v, step), 0.4);
  }
  Text({area.x - 10, area.y - 8}, label, 0.45);
}

void Canvas::Legend(cv::Point at, const std::vector<std::pair<std::string, cv::Scalar>>& entries) {
  for (size_t i = 0; i < entries.size(); ++i) {
    const cv::Point p = at + cv::Point(0, int(i) * 18);
    cv::rectangle(img_, p + cv::Point(0, -9), p + cv::Point(14, 3), entries[i].second, cv::FILLED);
    Text(p + cv::Point(20, 2), entries[i].first, 0.45);
  }
}

void Canvas::Box(const Axes& a, double x, double hw, std::vector<double> v, cv::Scalar color) {
  if (v.empty()) return;
  std::sort(v.begin(), v.end());
  auto q = [&](double p) {
    const double h = (v.size() - 1) * p;
    const size_t lo = size_t(std::floor(h)), hi = std::min(lo + 1, v.size() - 1);
    return v[lo] + (h - lo) * (v[hi] - v[lo]);
  };
  const double q1 = q(0.25), q2 = q(0.5), q3 = q(0.75), iqr = q3 - q1;
  double lo = q1, hi = q3;
  for (double s : v) {
    if (s >= q1 - 1.5 * iqr) {
      lo = s;
      break;
    }
  }
  for (auto it = v.rbegin(); it != v.rend(); ++it) {
    if (*it <= q3 + 1.5 * iqr) {
      hi = *it;
      break;
    }
  }
  const cv::Point2d b0 = a.ToPixel(x - hw, q3), b1 = a.ToPixel(x + hw, q1);
  cv::Mat overlay = img_.clone();
  cv::rectangle(overlay, cv::Point(int(b0.x), int(b0.y)), cv::Point(int(b1.x), int(b1.y)), color,
                cv::FILLED);
  cv::addWeighted(overlay, 0.35, img_, 0.65, 0, img_);
  cv::rectangle(img_, cv::Point(int(b0.x), int(b0.y)), cv::Point(int(b1.x), int(b1.y)), color, 2);
  const cv::Point2d m0 = a.ToPixel(x - hw, q2), m1 = a.ToPixel(x + hw, q2);
  cv::line(img_, cv::Point(int(m0.x), int(m0.y)), cv::Point(int(m1.x), int(m1.y)), kBlack, 2);
  const cv::Point2d w0 = a.ToPixel(x, lo), w1 = a.ToPixel(x, q1), w2 = a.ToPixel(x, q3),
                    w3 = a.ToPixel(x, hi);
  cv::line(img_, cv::Point(int(w0.x), int(w0.y)), cv::Point(int(w1.x), int(w1.y)), color, 1);
  cv::line(img_, cv::Point(int(w2.x), int(w2.y)), cv::Point(int(w3.x), int(w3.y)), color, 1);
  std::vector<double> ox, oy;
  for (double s : v) {
    if (s < lo || s > hi) {
      ox.push_back(x);
      oy.push_back(s);
    }
  }
  Points(a, ox, oy, color, 2);
}

common::Status Canvas::Save(const std::string& path) const {
  const std::string tmp = path + ".tmp.png";
  if (!cv::imwrite(tmp, img_)) return common::Internal("cannot write '" + tmp + "'");
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) return common::Internal("cannot rename '" + tmp + "': " + ec.message());
  return common::OkStatus();
}

}  // namespace navmark::eval
