// A small plotting canvas on OpenCV for the evaluation's figures: axes with round-number
// ticks, lines, points, boxes, filled cells, a colour bar and a legend, saved as PNG.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "common/status.h"

namespace navmark::eval {

// Colour i of a palette that stays distinguishable for a few runs (BGR).
cv::Scalar RunColor(int i);
// Viridis colour of t in [0, 1] (BGR).
cv::Scalar Viridis(double t);

class Canvas {
 public:
  Canvas(int width, int height, const std::string& title);

  // A panel occupying `area` of the canvas with data ranges [x0, x1] x [y0, y1].
  struct Axes {
    cv::Rect area;
    double x0 = 0, x1 = 1, y0 = 0, y1 = 1;
    cv::Point2d ToPixel(double x, double y) const;
  };
  // Draws the frame, ticks, grid and labels. `ticks` false for map panels; `x_ticks` false
  // where the x axis only places categories (box plots).
  Axes AddAxes(cv::Rect area, double x0, double x1, double y0, double y1, const std::string& xlabel,
               const std::string& ylabel, bool ticks = true, bool x_ticks = true);
  void Polyline(const Axes& a, const std::vector<double>& x, const std::vector<double>& y,
                cv::Scalar color, int thickness = 1);
  void Points(const Axes& a, const std::vector<double>& x, const std::vector<double>& y,
              cv::Scalar color, int radius = 2);
  void FillRect(const Axes& a, double x0, double y0, double x1, double y1, cv::Scalar color);
  void RectOutline(const Axes& a, double x0, double y0, double x1, double y1, cv::Scalar color);
  void Text(cv::Point at, const std::string& s, double scale = 0.45, cv::Scalar color = {0, 0, 0});
  // Vertical colour bar at `area` for [lo, hi] with a label.
  void ColorBar(cv::Rect area, double lo, double hi, const std::string& label);
  void Legend(cv::Point at, const std::vector<std::pair<std::string, cv::Scalar>>& entries);
  // Box plot of `values` at x position `x` (box: quartiles; whiskers: 1.5 IQR; dots beyond).
  void Box(const Axes& a, double x, double half_width, std::vector<double> values,
           cv::Scalar color);

  const cv::Mat& image() const { return img_; }
  // PNG, written to a temporary name and renamed.
  common::Status Save(const std::string& path) const;

 private:
  cv::Mat img_;
};

// Round tick positions covering [lo, hi], about `n` of them.
std::vector<double> NiceTicks(double lo, double hi, int n = 6);

}  // namespace navmark::eval
