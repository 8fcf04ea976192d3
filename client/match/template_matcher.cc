#include "client/match/template_matcher.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

namespace navmark::client::match {
namespace {

constexpr int kInner = TemplateChannels::kInner;
constexpr int kC = TemplateChannels::kC;
constexpr int kCC = TemplateChannels::kCoarseC;
// Scores below any correlation: a window too little of which is ground (or without
// variance), and one not scored yet or off the grid.
constexpr double kUnmeasurable = -2;
constexpr double kNotScored = -3;

// The integer grid position of a template's inner top-left corner, and what rounding left.
// The patch's centre is at patch coordinate 15.5 (between its pixels 15 and 16).
cv::Point TopLeft(const Eigen::Vector2d& centre, Eigen::Vector2d* frac) {
  const Eigen::Vector2d tl = centre - Eigen::Vector2d::Constant(15.5 - TemplateChannels::kBorder);
  const cv::Point p(int(std::lround(tl.x())), int(std::lround(tl.y())));
  *frac = tl - Eigen::Vector2d(p.x, p.y);
  return p;
}

// The rectified frame as the fine stage reads it: integral images of its channels' sum and
// sum of squares over its support, for each window's mean and variance, and of the support
// itself, for how much of a window is ground.
struct FineGrid {
  const cv::Mat* grid;     // CV_32FC(kC)
  const cv::Mat* support;  // CV_8U, non-zero where the channels are the image's
  cv::Mat sum, sum2;       // CV_64F integrals, (H + 1) x (W + 1)
  cv::Mat seen;            // CV_32S integral of the support (pixels)
  template <typename T>
  T WindowSum(const cv::Mat& i, int x, int y) const {
    return i.at<T>(y + kInner, x + kInner) - i.at<T>(y, x + kInner) - i.at<T>(y + kInner, x) +
           i.at<T>(y, x);
  }
};

FineGrid MakeFineGrid(const cv::Mat& grid, const cv::Mat& support) {
  FineGrid g{&grid, &support, {}, {}, {}};
  cv::Mat s(grid.size(), CV_32F), s2(grid.size(), CV_32F);
  for (int y = 0; y < grid.rows; ++y) {
    const float* p = grid.ptr<float>(y);
    const uint8_t* m = support.ptr<uint8_t>(y);
    for (int x = 0; x < grid.cols; ++x, p += kC) {
      float a = 0, b = 0;
      if (m[x]) {
        for (int c = 0; c < kC; ++c) a += p[c], b += p[c] * p[c];
      }
      s.at<float>(y, x) = a;
      s2.at<float>(y, x) = b;
    }
  }
  cv::integral(s, g.sum, CV_64F);
  cv::integral(s2, g.sum2, CV_64F);
  cv::integral(support != 0, g.seen, CV_32S);
  return g;
}

// Normalised correlation of template t at grid top-left (x, y), over all channels and the
// window's support only. Where the window is all ground, the template is mean-free and of
// unit norm, so the window's mean drops out of the dot product. Where part of it is not (the
// frame's edge), the template's mean and norm are taken over the part that is (masked
// normalised correlation, Padfield, IEEE TIP 2012): counted as ground, the zeros there would
// score a window by how much ground it holds, pulling a template near the edge inwards by a
// tenth of a pixel, which across the frame reads as a scale, a camera 0.6 m too high in a
// bank. kUnmeasurable when less than `min_seen` pixels of it are ground.
double Ncc(const FineGrid& g, const TemplateChannels& t, int x, int y, int min_seen) {
  constexpr int kRow = kInner * kC;
  const int seen = g.WindowSum<int>(g.seen, x, y) / 255;
  if (seen < min_seen) return kUnmeasurable;
  const double sum = g.WindowSum<double>(g.sum, x, y);
  const double sum2 = g.WindowSum<double>(g.sum2, x, y);
  if (seen == kInner * kInner) {
    float dot = 0;
    for (int r = 0; r < kInner; ++r) {
      const Eigen::Map<const Eigen::VectorXf> gr(g.grid->ptr<float>(y + r) + size_t(x) * kC, kRow);
      const Eigen::Map<const Eigen::VectorXf> tr(t.fine.data() + size_t(r) * kRow, kRow);
      dot += gr.dot(tr);
    }
    const double var = sum2 - sum * sum / (double(kC) * kInner * kInner);
    return var > 1e-12 ? dot / std::sqrt(var) : kUnmeasurable;
  }
  double dot = 0, t_sum = 0, t_sum2 = 0;
  for (int r = 0; r < kInner; ++r) {
    const float* gr = g.grid->ptr<float>(y + r) + size_t(x) * kC;
    const float* tr = t.fine.data() + size_t(r) * kRow;
    // A row all ground (most are: the edge crosses a few) in whole vectors.
    const int row_seen = g.seen.at<int>(y + r + 1, x + kInner) - g.seen.at<int>(y + r + 1, x) -
                         g.seen.at<int>(y + r, x + kInner) + g.seen.at<int>(y + r, x);
    if (row_seen == 0) continue;
    const uint8_t* m = g.support->ptr<uint8_t>(y + r) + x;
    // Ground in one run (an edge crosses the row once): that segment in whole vectors too.
    int first = 0, last = kInner - 1;
    while (!m[first]) ++first;
    while (!m[last]) --last;
    if (255 * (last - first + 1) == row_seen) {
      const int len = (last - first + 1) * kC;
      const Eigen::Map<const Eigen::VectorXf> gv(gr + first * kC, len), tv(tr + first * kC, len);
      dot += gv.dot(tv);
      t_sum += tv.sum();
      t_sum2 += tv.squaredNorm();
      continue;
    }
    for (int i = 0; i < kInner; ++i) {
      if (!m[i]) continue;
      for (int c = 0; c < kC; ++c) {
        const double tv = tr[i * kC + c];
        dot += tv * gr[i * kC + c];
        t_sum += tv;
        t_sum2 += tv * tv;
      }
    }
  }
  const double n = double(kC) * seen;
  const double var_t = t_sum2 - t_sum * t_sum / n, var_g = sum2 - sum * sum / n;
  return var_t > 1e-12 && var_g > 1e-12 ? (dot - t_sum * sum / n) / std::sqrt(var_t * var_g)
                                        : kUnmeasurable;
}

// Peak of a parabola through three samples, as an offset from the middle one.
double Parabola(double a, double b, double c) {
  const double d = a - 2 * b + c;
  return d < 0 ? std::clamp(0.5 * (a - c) / d, -0.5, 0.5) : 0.0;
}

// Planes of `side` x `side`: the mean of each s x s block of `src` (planes of 2 side), kCC
// of them.
std::vector<float> Halve(const std::vector<float>& src, int side) {
  std::vector<float> out(size_t(kCC) * side * side);
  const int big = 2 * side;
  for (int c = 0; c < kCC; ++c) {
    const float* p = src.data() + size_t(c) * big * big;
    for (int y = 0; y < side; ++y) {
      for (int x = 0; x < side; ++x) {
        out[size_t((c * side + y) * side + x)] =
            0.25f * (p[2 * y * big + 2 * x] + p[2 * y * big + 2 * x + 1] +
                     p[(2 * y + 1) * big + 2 * x] + p[(2 * y + 1) * big + 2 * x + 1]);
      }
    }
  }
  return out;
}

struct CoarsePlacement {
  const TemplateChannels* t;
  cv::Point tl;  // inner top-left in the full grid
};
struct CoarseResult {
  Eigen::Vector2i shift = Eigen::Vector2i::Zero();  // full-grid pixels
  double peak_ratio = 0;
};

// C(s) = sum_x canvas(x) . grid(x + s) for |s| <= R over all channels, by FFT (Ye et al.
// §III-C), at 1 / scale of the resolution with adjacent directions summed (a quarter of the
// DFTs' cost or less; the fine stage restores the precision). The canvas holds every
// template at its predicted place, each of unit norm so that each votes alike. Zero-padded
// to N >= size + R, no shift in the window wraps onto the image.
CoarseResult CoarseShift(const cv::Mat& full, const std::vector<CoarsePlacement>& placed, int R,
                         int scale) {
  const int W = full.cols / scale, H = full.rows / scale, side = kInner / scale;
  const cv::Size N(cv::getOptimalDFTSize(W + R + 1), cv::getOptimalDFTSize(H + R + 1));
  cv::Mat acc;
  for (int c = 0; c < kCC; ++c) {
    cv::Mat g = cv::Mat::zeros(N, CV_32F), t = cv::Mat::zeros(N, CV_32F);
    // Each coarse pixel: the mean of its scale x scale block, two directions summed.
    const float norm = 1.0f / float(scale * scale);
    for (int y = 0; y < H; ++y) {
      float* o = g.ptr<float>(y);
      for (int yy = 0; yy < scale; ++yy) {
        const float* p = full.ptr<float>(y * scale + yy) + 2 * c;
        for (int x = 0; x < W; ++x) {
          for (int xx = 0; xx < scale; ++xx, p += kC) o[x] += p[0] + p[1];
        }
      }
      for (int x = 0; x < W; ++x) o[x] *= norm;
    }
    for (const CoarsePlacement& p : placed) {
      const int x = int(std::lround(double(p.tl.x) / scale)),
                y = int(std::lround(double(p.tl.y) / scale));
      if (x < 0 || y < 0 || x + side > W || y + side > H) continue;
      const std::vector<float>& planes = scale == 2 ? p.t->half : p.t->quarter;
      for (int r = 0; r < side; ++r) {
        float* row = t.ptr<float>(y + r) + x;
        const float* src = planes.data() + size_t((c * side + r) * side);
        for (int i = 0; i < side; ++i) row[i] += src[i];
      }
    }
    cv::Mat G, T, prod;
    cv::dft(g, G, 0, H);
    cv::dft(t, T, 0, H);
    cv::mulSpectrums(G, T, prod, 0, /*conjB=*/true);
    if (acc.empty()) {
      acc = prod;
    } else {
      acc += prod;
    }
  }
  cv::Mat corr;
  cv::dft(acc, corr, cv::DFT_INVERSE | cv::DFT_REAL_OUTPUT | cv::DFT_SCALE);
  auto at = [&](int sx, int sy) {
    return corr.at<float>((sy + N.height) % N.height, (sx + N.width) % N.width);
  };
  CoarseResult out;
  float best = -1e30f;
  for (int sy = -R; sy <= R; ++sy) {
    for (int sx = -R; sx <= R; ++sx) {
      if (at(sx, sy) > best) best = at(sx, sy), out.shift = {sx, sy};
    }
  }
  float second = -1e30f;
  for (int sy = -R; sy <= R; ++sy) {
    for (int sx = -R; sx <= R; ++sx) {
      if (std::max(std::abs(sx - out.shift.x()), std::abs(sy - out.shift.y())) >= 3) {
        second = std::max(second, at(sx, sy));
      }
    }
  }
  out.peak_ratio = second > 0 ? best / second : (best > 0 ? 1e9 : 0);
  out.shift *= scale;
  return out;
}

}  // namespace

TemplateChannels TemplateChannelsFromPatch(const uint8_t* patch, features::ChannelKind kind) {
  const cv::Mat p(32, 32, CV_8U, const_cast<uint8_t*>(patch));
  const cv::Mat full = features::ChannelImage(kind, p);
  TemplateChannels t;
  constexpr int b = TemplateChannels::kBorder;
  t.fine.resize(size_t(kInner) * kInner * kC);
  double mean = 0;
  for (int y = 0; y < kInner; ++y) {
    const float* src = full.ptr<float>(y + b) + b * kC;
    std::copy(src, src + kInner * kC, t.fine.begin() + size_t(y) * kInner * kC);
  }
  for (float v : t.fine) mean += v;
  mean /= double(t.fine.size());
  double n2 = 0;
  for (float& v : t.fine) {
    v = float(v - mean);
    n2 += double(v) * v;
  }
  if (n2 <= 1e-12) return t;
  t.flat = false;
  const float inv = float(1 / std::sqrt(n2));
  for (float& v : t.fine) v *= inv;
  // Planar, adjacent directions summed, at full resolution; then halved twice.
  std::vector<float> planes(size_t(kCC) * kInner * kInner);
  for (int c = 0; c < kCC; ++c) {
    for (int i = 0; i < kInner * kInner; ++i) {
      planes[size_t(c * kInner * kInner + i)] =
          t.fine[size_t(i * kC + 2 * c)] + t.fine[size_t(i * kC + 2 * c + 1)];
    }
  }
  t.half = Halve(planes, kInner / 2);
  t.quarter = Halve(t.half, kInner / 4);
  return t;
}

TemplateMatchResult MatchTemplates(const cv::Mat& grid, const cv::Mat& support,
                                   const std::vector<const TemplateChannels*>& templates,
                                   const std::vector<Eigen::Vector2d>& predicted,
                                   const TemplateMatchOptions& o) {
  TemplateMatchResult out;
  const int W = grid.cols, H = grid.rows;
  const int R = std::max(0, o.radius_px);
  // Templates whose footprint the frame sees.
  struct Placed {
    int index;
    cv::Point tl;
    Eigen::Vector2d frac;
  };
  std::vector<Placed> placed;
  const FineGrid fine = MakeFineGrid(grid, support);
  const int min_seen = int(std::ceil(o.min_valid * kInner * kInner));
  // Windows around a peak are scored with a little less ground than the peak must hold, so
  // that a template just inside the limit still has the neighbours its sub-pixel place needs.
  const int min_scored = int(std::ceil(std::max(0.5, o.min_valid - 0.1) * kInner * kInner));
  for (size_t i = 0; i < templates.size(); ++i) {
    if (templates[i]->flat) continue;
    Placed p{int(i), {}, {}};
    p.tl = TopLeft(predicted[i], &p.frac);
    if (p.tl.x < 0 || p.tl.y < 0 || p.tl.x + kInner > W || p.tl.y + kInner > H) continue;
    if (fine.WindowSum<int>(fine.seen, p.tl.x, p.tl.y) / 255 < min_seen) continue;
    placed.push_back(p);
  }
  out.used = int(placed.size());
  if (placed.empty()) return out;

  // A narrow window is searched by each template alone; a wide one by the coarse stage first.
  int r = std::max(1, o.fine_radius_px);
  if (R <= r + 3) {
    r = std::max(r, R);
  } else {
    const int scale = R > 60 ? 4 : 2;
    std::vector<CoarsePlacement> coarse;
    for (const Placed& p : placed) coarse.push_back({templates[size_t(p.index)], p.tl});
    const CoarseResult c = CoarseShift(grid, coarse, R / scale + 1, scale);
    out.shift = c.shift;
    out.peak_ratio = c.peak_ratio;
    r += scale - 1;
  }

  // Fine: each template's own peak within +- r of the common shift, first on every second
  // offset (the channels are smoothed: a peak is wider than 2 px), then around the best one.
  const int side = 2 * r + 1;
  std::vector<double> s(size_t(side * side));
  for (const Placed& p : placed) {
    const TemplateChannels& t = *templates[size_t(p.index)];
    const int x0 = p.tl.x + out.shift.x(), y0 = p.tl.y + out.shift.y();
    std::fill(s.begin(), s.end(), kNotScored);
    double top = kNotScored;
    int bx = 0, by = 0;
    auto score = [&](int dx, int dy) {
      double& v = s[size_t((dy + r) * side + dx + r)];
      const int x = x0 + dx, y = y0 + dy;
      if (v > kNotScored || x < 0 || y < 0 || x + kInner > W || y + kInner > H) return;
      v = Ncc(fine, t, x, y, min_scored);
      if (v > top) top = v, bx = dx, by = dy;
    };
    const int step = r >= 3 ? 2 : 1;
    for (int dy = -r; dy <= r; dy += step) {
      for (int dx = -r; dx <= r; dx += step) score(dx, dy);
    }
    if (step > 1) {
      // Around the best, until it is a peak of its 3 x 3 neighbourhood.
      for (int round = 0; round < 4; ++round) {
        const int cx = bx, cy = by;
        for (int dy = std::max(-r, cy - 1); dy <= std::min(r, cy + 1); ++dy) {
          for (int dx = std::max(-r, cx - 1); dx <= std::min(r, cx + 1); ++dx) score(dx, dy);
        }
        if (bx == cx && by == cy) break;
      }
    }
    // A peak on the window's edge may be a slope towards a better one outside it.
    if (top < o.min_score || std::abs(bx) == r || std::abs(by) == r) continue;
    auto S = [&](int dx, int dy) { return s[size_t((dy + r) * side + dx + r)]; };
    // A peak too little of which is ground is not a measurement, nor one next to a window that
    // cannot be scored (the frame's edge): that has no sub-pixel place.
    if (fine.WindowSum<int>(fine.seen, x0 + bx, y0 + by) / 255 < min_seen) continue;
    if (std::min({S(bx - 1, by), S(bx + 1, by), S(bx, by - 1), S(bx, by + 1)}) < -1) continue;
    const double ox = Parabola(S(bx - 1, by), top, S(bx + 1, by));
    const double oy = Parabola(S(bx, by - 1), top, S(bx, by + 1));
    TemplateMatch m;
    m.index = p.index;
    m.score = top;
    // Back from the inner top-left to the centre, with the rounding put back.
    m.grid = predicted[size_t(p.index)] - p.frac +
             Eigen::Vector2d(out.shift.x() + bx + ox, out.shift.y() + by + oy);
    out.matches.push_back(m);
  }
  return out;
}

}  // namespace navmark::client::match
