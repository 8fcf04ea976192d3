#include "eval/figures.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <numbers>

#include "common/geodesy.h"
#include "common/tiles.h"
#include "eval/plot.h"

namespace navmark::eval {
namespace fs = std::filesystem;

namespace {

double MercY(double lat_deg) {
  return std::log(std::tan(std::numbers::pi / 4 + common::DegToRad(lat_deg) / 2));
}
double MercX(double lon_deg) { return common::DegToRad(lon_deg); }

std::string Slug(const std::string& s) {
  std::string o;
  for (char c : s) o += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
  return o.empty() ? "run" : o;
}

struct Extent {
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  void Add(double x, double y) {
    x0 = std::min(x0, x);
    x1 = std::max(x1, x);
    y0 = std::min(y0, y);
    y1 = std::max(y1, y);
  }
  // Pads to the aspect of a `w` x `h` panel plus 5 %.
  void Fit(int w, int h) {
    double cx = (x0 + x1) / 2, cy = (y0 + y1) / 2;
    double sx = std::max(x1 - x0, 1e-9) * 1.1, sy = std::max(y1 - y0, 1e-9) * 1.1;
    if (sx / sy > double(w) / h)
      sy = sx * h / w;
    else
      sx = sy * w / h;
    x0 = cx - sx / 2;
    x1 = cx + sx / 2;
    y0 = cy - sy / 2;
    y1 = cy + sy / 2;
  }
};

common::StatusOr<std::string> TimeSeries(const std::vector<RunMetrics>& m, const std::string& dir) {
  Canvas c(1200, 1000, "Fine-tracking error against time (cf. Figure 31)");
  double t0 = 1e300, t1 = -1e300;
  for (const auto& r : m) {
    for (const auto& e : r.tracking.errors) {
      t0 = std::min(t0, e.time_s);
      t1 = std::max(t1, e.time_s);
    }
  }
  const char* names[] = {"north error (m)", "east error (m)", "down error (m)",
                         "3-D RSS error (m)"};
  for (int k = 0; k < 4; ++k) {
    double lo = k == 3 ? 0 : 1e300, hi = -1e300;
    for (const auto& r : m) {
      for (const auto& e : r.tracking.errors) {
        const double v = k == 0 ? e.n : k == 1 ? e.e : k == 2 ? e.d : e.rss;
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
    }
    const double pad = 0.05 * std::max(hi - lo, 1e-3);
    auto a = c.AddAxes({90, 60 + k * 230, 1060, 170}, t0, t1, k == 3 ? 0 : lo - pad, hi + pad,
                       k == 3 ? "time (s)" : "", names[k]);
    for (size_t i = 0; i < m.size(); ++i) {
      std::vector<double> x, y;
      for (const auto& e : m[i].tracking.errors) {
        x.push_back(e.time_s);
        y.push_back(k == 0 ? e.n : k == 1 ? e.e : k == 2 ? e.d : e.rss);
      }
      c.Polyline(a, x, y, RunColor(int(i)), 1);
      c.Points(a, x, y, RunColor(int(i)), 2);
    }
  }
  std::vector<std::pair<std::string, cv::Scalar>> legend;
  for (size_t i = 0; i < m.size(); ++i) legend.emplace_back(m[i].label, RunColor(int(i)));
  c.Legend({960, 50}, legend);
  const std::string path = (fs::path(dir) / "error_timeseries.png").string();
  NAVMARK_RETURN_IF_ERROR(c.Save(path));
  return path;
}

common::StatusOr<std::string> Boxes(const std::vector<RunMetrics>& m, const std::string& dir) {
  Canvas c(std::max(720, 160 * int(m.size()) + 300), 700,
           "3-D RSS and horizontal error by run (cf. Figure 41)");
  double hi = 0;
  for (const auto& r : m) hi = std::max(hi, r.tracking.rss.max);
  const int n = int(m.size());
  auto a = c.AddAxes({90, 60, c.image().cols - 130, 560}, 0, 2.0 * n, 0, hi * 1.05 + 1e-3, "",
                     "error (m)", true, false);
  for (int i = 0; i < n; ++i) {
    std::vector<double> rss, hor;
    for (const auto& e : m[i].tracking.errors) {
      rss.push_back(e.rss);
      hor.push_back(std::hypot(e.n, e.e));
    }
    c.Box(a, 2.0 * i + 0.6, 0.3, rss, RunColor(i));
    c.Box(a, 2.0 * i + 1.4, 0.3, hor, RunColor(i) * 0.6);
    const cv::Point2d p = a.ToPixel(2.0 * i + 0.2, 0);
    c.Text({int(p.x), int(p.y) + 20}, m[i].label, 0.45);
    c.Text({int(p.x), int(p.y) + 38},
           "RSS | horiz., " + std::to_string(m[i].tracking.fixes) + " fixes", 0.4);
  }
  const std::string path = (fs::path(dir) / "error_boxplot.png").string();
  NAVMARK_RETURN_IF_ERROR(c.Save(path));
  return path;
}

common::StatusOr<std::string> ErrorMap(const flight::Flight& flight, const RunMetrics& r, int index,
                                       const std::string& dir) {
  double lon0 = 1e300, lon1 = -1e300, lat0 = 1e300, lat1 = -1e300;
  for (const auto& f : flight.frames) {
    lon0 = std::min(lon0, f.lon_deg);
    lon1 = std::max(lon1, f.lon_deg);
    lat0 = std::min(lat0, f.lat_deg);
    lat1 = std::max(lat1, f.lat_deg);
  }
  const int z = MapZoomFor(lon0, lon1, lat0, lat1);
  struct Acc {
    double sum = 0;
    int n = 0;
  };
  std::map<std::pair<uint32_t, uint32_t>, Acc> tiles;
  double worst = 0;
  for (const auto& e : r.tracking.errors) {
    auto t = common::TileForLonLat(e.lon_deg, e.lat_deg, z);
    if (!t.ok()) continue;
    auto& acc = tiles[{t->x, t->y}];
    acc.sum += e.rss;
    ++acc.n;
  }
  for (const auto& [k, a] : tiles) worst = std::max(worst, a.sum / a.n);
  const int W = 900, H = 760;
  Canvas c(W + 180, H + 120,
           "Mean 3-D RSS error by tile, zoom " + std::to_string(z) + ": " + r.label +
               " (cf. Figure 43)");
  Extent ext;
  for (const auto& f : flight.frames) ext.Add(MercX(f.lon_deg), MercY(f.lat_deg));
  for (const auto& [k, a] : tiles) {
    const auto b = common::TileBounds({z, k.first, k.second});
    ext.Add(MercX(b.min_lon), MercY(b.min_lat));
    ext.Add(MercX(b.max_lon), MercY(b.max_lat));
  }
  ext.Fit(W, H);
  auto ax = c.AddAxes({60, 60, W, H}, ext.x0, ext.x1, ext.y0, ext.y1,
                      "Web Mercator, north up; grey: no fix; line: ground track", "", false);
  // Every tile the view touches, outlined; tiles with fixes coloured by their mean error.
  auto tl = common::TileForLonLat(
      common::RadToDeg(ext.x0),
      common::RadToDeg(2 * std::atan(std::exp(ext.y1)) - std::numbers::pi / 2), z);
  auto br = common::TileForLonLat(
      common::RadToDeg(ext.x1),
      common::RadToDeg(2 * std::atan(std::exp(ext.y0)) - std::numbers::pi / 2), z);
  if (tl.ok() && br.ok()) {
    for (uint32_t x = tl->x; x <= br->x; ++x) {
      for (uint32_t y = tl->y; y <= br->y; ++y) {
        const auto b = common::TileBounds({z, x, y});
        auto it = tiles.find({x, y});
        const cv::Scalar col = it == tiles.end()
                                   ? cv::Scalar(235, 235, 235)
                                   : Viridis(worst > 0 ? it->second.sum / it->second.n / worst : 0);
        c.FillRect(ax, MercX(b.min_lon), MercY(b.min_lat), MercX(b.max_lon), MercY(b.max_lat), col);
        c.RectOutline(ax, MercX(b.min_lon), MercY(b.min_lat), MercX(b.max_lon), MercY(b.max_lat),
                      {190, 190, 190});
      }
    }
  }
  std::vector<double> x, y;
  for (const auto& f : flight.frames) {
    x.push_back(MercX(f.lon_deg));
    y.push_back(MercY(f.lat_deg));
  }
  c.Polyline(ax, x, y, {0, 0, 0}, 2);
  c.ColorBar({W + 90, 90, 24, H - 100}, 0, worst, "mean RSS (m)");
  const std::string path =
      (fs::path(dir) / ("error_map_" + std::to_string(index) + "_" + Slug(r.label) + ".png"))
          .string();
  NAVMARK_RETURN_IF_ERROR(c.Save(path));
  return path;
}

common::StatusOr<std::string> Posterior(const flight::Flight& flight, const flight::RunOutput& run,
                                        int index, const std::string& dir) {
  const int W = 900, H = 760;
  Canvas c(W + 180, H + 120,
           "Wide-area posterior summed over the flight: " + run.label + " (cf. Figure 18)");
  Extent ext;
  double lo = 1e300, hi = -1e300;
  for (const auto& cell : run.posterior) {
    ext.Add(MercX(cell.min_lon_deg), MercY(cell.min_lat_deg));
    ext.Add(MercX(cell.max_lon_deg), MercY(cell.max_lat_deg));
    if (cell.mass > 0) {
      lo = std::min(lo, std::log10(cell.mass));
      hi = std::max(hi, std::log10(cell.mass));
    }
  }
  for (const auto& f : flight.frames) ext.Add(MercX(f.lon_deg), MercY(f.lat_deg));
  ext.Fit(W, H);
  if (!(hi > lo)) {
    lo = hi - 1;
  }
  lo = std::max(lo, hi - 6);  // six decades are enough to see the structure
  auto ax = c.AddAxes({60, 60, W, H}, ext.x0, ext.x1, ext.y0, ext.y1,
                      "Web Mercator, north up; white: true track; red: INS track", "", false);
  for (const auto& cell : run.posterior) {
    const double t = cell.mass > 0 ? (std::log10(cell.mass) - lo) / (hi - lo) : 0;
    c.FillRect(ax, MercX(cell.min_lon_deg), MercY(cell.min_lat_deg), MercX(cell.max_lon_deg),
               MercY(cell.max_lat_deg), Viridis(std::clamp(t, 0.0, 1.0)));
  }
  std::vector<double> x, y, ix, iy;
  for (const auto& f : flight.frames) {
    x.push_back(MercX(f.lon_deg));
    y.push_back(MercY(f.lat_deg));
    ix.push_back(MercX(f.ins.lon_deg));
    iy.push_back(MercY(f.ins.lat_deg));
  }
  c.Polyline(ax, ix, iy, {40, 40, 220}, 1);
  c.Polyline(ax, x, y, {255, 255, 255}, 2);
  c.ColorBar({W + 90, 90, 24, H - 100}, lo, hi, "log10 mass");
  const std::string path =
      (fs::path(dir) / ("posterior_" + std::to_string(index) + "_" + Slug(run.label) + ".png"))
          .string();
  NAVMARK_RETURN_IF_ERROR(c.Save(path));
  return path;
}

}  // namespace

int MapZoomFor(double min_lon, double max_lon, double min_lat, double max_lat, int tiles) {
  // Tiles are 360 / 2^z degrees of longitude wide; latitude spans stretch by 1 / cos(lat).
  const double lat = common::DegToRad((min_lat + max_lat) / 2);
  const double span = std::max({max_lon - min_lon, (max_lat - min_lat) / std::cos(lat), 1e-6});
  return std::clamp(int(std::lround(std::log2(tiles * 360.0 / span))), 1, 22);
}

// The navigation solution's horizontal error against time with its 3-sigma bound, the raw
// fixes' errors as points and the INS alone's on its own axis below.
common::StatusOr<std::string> NavFigure(const RunMetrics& r, int index, const std::string& dir) {
  Canvas c(1200, 720, "Navigation solution: " + r.label);
  const auto& pts = r.nav.points;
  double t0 = pts.front().time_s, t1 = pts.back().time_s, hi = 1e-3, ins_hi = 1e-3;
  for (const auto& p : pts) {
    hi = std::max({hi, std::hypot(p.n, p.e), 3 * std::max(p.sigma_n, p.sigma_e), p.fix_h});
    ins_hi = std::max(ins_hi, p.ins_h);
  }
  if (t1 <= t0) t1 = t0 + 1;
  auto a = c.AddAxes({90, 60, 1000, 380}, t0, t1, 0, hi * 1.05, "", "horizontal error (m)");
  std::vector<double> x, y, sig, fx, fy, ins;
  for (const auto& p : pts) {
    x.push_back(p.time_s);
    y.push_back(std::hypot(p.n, p.e));
    sig.push_back(3 * std::max(p.sigma_n, p.sigma_e));
    ins.push_back(p.ins_h);
    if (p.fix_h >= 0) fx.push_back(p.time_s), fy.push_back(p.fix_h);
  }
  c.Polyline(a, x, sig, {160, 160, 160}, 1);
  c.Points(a, fx, fy, RunColor(1), 2);
  c.Polyline(a, x, y, RunColor(0), 2);
  auto b = c.AddAxes({90, 500, 1000, 160}, t0, t1, 0, ins_hi * 1.05, "time (s)", "INS alone (m)");
  c.Polyline(b, x, ins, RunColor(2), 1);
  c.Legend({820, 70}, {{"solution", RunColor(0)},
                       {"3 sigma (largest axis)", {160, 160, 160}},
                       {"raw fixes", RunColor(1)},
                       {"INS alone (below)", RunColor(2)}});
  const std::string path =
      (fs::path(dir) / ("nav_" + std::to_string(index) + "_" + Slug(r.label) + ".png")).string();
  NAVMARK_RETURN_IF_ERROR(c.Save(path));
  return path;
}

common::StatusOr<std::vector<std::string>> DrawFigures(const flight::Flight& flight,
                                                       const std::vector<flight::RunOutput>& runs,
                                                       const std::vector<RunMetrics>& metrics,
                                                       const std::string& dir) {
  std::vector<std::string> out;
  std::vector<RunMetrics> tracking;
  for (const auto& m : metrics) {
    if (m.has_tracking && !m.tracking.errors.empty()) tracking.push_back(m);
  }
  if (!tracking.empty()) {
    NAVMARK_ASSIGN_OR_RETURN(auto a, TimeSeries(tracking, dir));
    NAVMARK_ASSIGN_OR_RETURN(auto b, Boxes(tracking, dir));
    out.push_back(a);
    out.push_back(b);
    for (size_t i = 0; i < tracking.size(); ++i) {
      NAVMARK_ASSIGN_OR_RETURN(auto p, ErrorMap(flight, tracking[i], int(i), dir));
      out.push_back(p);
    }
  }
  for (size_t i = 0; i < metrics.size(); ++i) {
    if (metrics[i].has_nav && metrics[i].nav.scored > 1) {
      NAVMARK_ASSIGN_OR_RETURN(auto p, NavFigure(metrics[i], int(i), dir));
      out.push_back(p);
    }
  }
  for (size_t i = 0; i < runs.size(); ++i) {
    if (!runs[i].posterior.empty()) {
      NAVMARK_ASSIGN_OR_RETURN(auto p, Posterior(flight, runs[i], int(i), dir));
      out.push_back(p);
    }
  }
  return out;
}

}  // namespace navmark::eval
