#include "client/search/template_search.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "client/match/ground_rectification.h"
#include "common/stopwatch.h"
#include "features/oriented_gradients.h"
#include "features/template_patch.h"

namespace navmark::client::search {
namespace {

constexpr int kSide = features::kTemplateSide;
constexpr int kPatchBytes = kSide * kSide;
constexpr int kC = features::kGradientChannels / 2;  // adjacent directions summed

double Median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// An image's oriented-gradient channels with adjacent directions summed (kC planes), zero
// where the image is not (`valid` eroded by the channels' support), and `ok` that mask.
std::vector<cv::Mat> CoarseChannels(const cv::Mat& grey, const cv::Mat& valid,
                                    features::ChannelKind kind, cv::Mat* ok) {
  const cv::Mat ch = features::ChannelImage(kind, grey, valid, 2.0);
  cv::erode(valid != 0, *ok, cv::Mat(), cv::Point(-1, -1), 2);
  std::vector<cv::Mat> out(kC);
  for (auto& m : out) m.create(grey.size(), CV_32F);
  for (int y = 0; y < grey.rows; ++y) {
    const float* p = ch.ptr<float>(y);
    const uint8_t* m = ok->ptr<uint8_t>(y);
    for (int x = 0; x < grey.cols; ++x, p += 2 * kC) {
      for (int c = 0; c < kC; ++c)
        out[size_t(c)].at<float>(y, x) = m[x] ? p[2 * c] + p[2 * c + 1] : 0;
    }
  }
  return out;
}

// Mean over the masked pixels of every plane removed; zero outside the mask.
void RemoveMean(std::vector<cv::Mat>* planes, const cv::Mat& ok) {
  const int n = cv::countNonZero(ok);
  if (n == 0) return;
  double sum = 0;
  for (const auto& p : *planes) sum += cv::sum(p)[0];
  const float mean = float(sum / (double(n) * planes->size()));
  for (auto& p : *planes) {
    cv::subtract(p, mean, p);
    p.setTo(0, ok == 0);
  }
}

}  // namespace

Eigen::Vector2d TemplateSearch::PixelToNe(const Eigen::Vector2d& uv) const {
  return {north0_ - uv.y() * gsd_, east0_ + uv.x() * gsd_};
}
Eigen::Vector2d TemplateSearch::NeToPixel(const Eigen::Vector2d& ne) const {
  return {(ne.y() - east0_) / gsd_, (north0_ - ne.x()) / gsd_};
}

// A template landmark where the map holds it: its place in the local frame, its pixel size, its
// patch.
struct TemplateSearch::Placed {
  Eigen::Vector2d ne;
  double gsd;
  const uint8_t* patch;
};

common::StatusOr<std::unique_ptr<TemplateSearch>> TemplateSearch::Create(
    const SearchGrid& grid, const std::vector<const v1::LandmarkColumns*>& tiles,
    const common::PinholeIntrinsics& camera, double terrain_m, double agl_m,
    TemplateSearchOptions o) {
  const common::Stopwatch clock;
  if (!(agl_m > 1)) return common::InvalidArgument("the search needs a height above the ground");
  std::unique_ptr<TemplateSearch> s(new TemplateSearch(grid, o));
  s->terrain_h_ = terrain_m;
  NAVMARK_ASSIGN_OR_RETURN(const std::vector<Placed> placed,
                           s->PlaceTemplates(grid, tiles, camera, agl_m));
  cv::Mat ok;
  const std::vector<cv::Mat> ch = s->BuildMap(placed, &ok);
  s->MapCells(grid, ok);
  s->BuildBlocks(grid, ch, ok, camera, agl_m);
  s->BoundCells(grid);
  s->build_ms_ = clock.Ms();
  return s;
}

common::StatusOr<std::vector<TemplateSearch::Placed>> TemplateSearch::PlaceTemplates(
    const SearchGrid& grid, const std::vector<const v1::LandmarkColumns*>& tiles,
    const common::PinholeIntrinsics& camera, double agl_m) {
  // The local frame at the grid's centre; the map's box in it.
  const auto nw = grid.Bounds(0), se = grid.Bounds(grid.size() - 1);
  const double lat0 = (nw.max_lat + se.min_lat) / 2, lon0 = (nw.min_lon + se.max_lon) / 2;
  local_ = std::make_unique<common::LocalNed>(
      common::Geodetic{common::DegToRad(lat0), common::DegToRad(lon0), 0});
  double n_lo = 1e300, n_hi = -1e300, e_lo = 1e300, e_hi = -1e300;
  for (double la : {se.min_lat, nw.max_lat}) {
    for (double lo : {nw.min_lon, se.max_lon}) {
      const Eigen::Vector2d ne =
          local_->ToNed({common::DegToRad(la), common::DegToRad(lo), 0}).head<2>();
      n_lo = std::min(n_lo, ne.x()), n_hi = std::max(n_hi, ne.x());
      e_lo = std::min(e_lo, ne.y()), e_hi = std::max(e_hi, ne.y());
    }
  }
  // The templates in the grid.
  std::vector<Placed> placed;
  std::vector<double> gsds;
  for (const v1::LandmarkColumns* t : tiles) {
    if (!t || t->descriptor_bytes() != kPatchBytes) continue;
    for (int i = 0; i < t->id_size(); ++i) {
      if (grid.CellOf(t->lat_deg(i), t->lon_deg(i)) < 0) continue;
      const auto ned = local_->ToNed(
          {common::DegToRad(t->lat_deg(i)), common::DegToRad(t->lon_deg(i)), t->height_m(i)});
      placed.push_back(
          {ned.head<2>(), t->abs_scale_m(i) / kSide,
           reinterpret_cast<const uint8_t*>(t->descriptors().data()) + size_t(i) * kPatchBytes});
      gsds.push_back(placed.back().gsd);
    }
  }
  if (placed.empty()) {
    return common::FailedPrecondition(
        "no cached template landmarks in the search extent (3 sigma of the INS position): "
        "preload it with --kind template");
  }
  // The map's pixel: twice the templates' pixel or the footprint's short side over
  // footprint_px, the coarser.
  const double tgsd = Median(gsds);
  const double short_side = agl_m * std::min(camera.width / camera.fx, camera.height / camera.fy);
  gsd_ = o_.gsd_m > 0 ? o_.gsd_m : std::max(2 * tgsd, short_side / o_.footprint_px);
  const double g = gsd_;
  north0_ = n_hi;
  east0_ = e_lo;
  size_ = cv::Size(int(std::ceil((e_hi - e_lo) / g)) + 1, int(std::ceil((n_hi - n_lo) / g)) + 1);
  if (double(size_.area()) > 64e6) {
    return common::OutOfRange("the search extent needs a map of " + std::to_string(size_.width) +
                              " x " + std::to_string(size_.height) + " pixels at " +
                              std::to_string(g) +
                              " m: narrow the INS prior or pass a coarser map pixel size");
  }
  return placed;
}

std::vector<cv::Mat> TemplateSearch::BuildMap(const std::vector<Placed>& placed, cv::Mat* ok) {
  // The mosaic: each template shrunk to the map's pixel size (area average, no aliasing),
  // then pasted at its sub-pixel place; overlaps averaged.
  const double g = gsd_;
  cv::Mat sum = cv::Mat::zeros(size_, CV_32F), weight = cv::Mat::zeros(size_, CV_32F);
  const cv::Rect whole(cv::Point(0, 0), size_);
  cv::Mat small, ones, warped, wwarped;
  for (const Placed& p : placed) {
    const int m = std::max(2, int(std::lround(kSide * p.gsd / g)));
    const cv::Mat patch(kSide, kSide, CV_8U, const_cast<uint8_t*>(p.patch));
    cv::resize(patch, small, cv::Size(m, m), 0, 0, cv::INTER_AREA);
    small.convertTo(small, CV_32F);
    ones = cv::Mat::ones(m, m, CV_32F);
    const double sc = kSide * p.gsd / g / m;  // map pixels per small-patch pixel
    const Eigen::Vector2d c = NeToPixel(p.ne);
    // Small pixel (a, b)'s centre lies (a + 0.5) sc - half from the patch's centre.
    const double half = kSide * p.gsd / g / 2;
    const cv::Point tl(int(std::floor(c.x() - half)) - 1, int(std::floor(c.y() - half)) - 1);
    const cv::Rect roi = cv::Rect(tl, cv::Size(m + 4, m + 4)) & whole;
    if (roi.empty()) continue;
    const cv::Matx23d a(sc, 0, c.x() - half + 0.5 * sc - 0.5 - roi.x, 0, sc,
                        c.y() - half + 0.5 * sc - 0.5 - roi.y);
    cv::warpAffine(small, warped, a, roi.size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
    cv::warpAffine(ones, wwarped, a, roi.size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
    sum(roi) += warped;
    weight(roi) += wwarped;
  }
  const cv::Mat known = weight > 0.5;
  cv::Mat mosaic;
  cv::divide(sum, cv::max(weight, 1e-6), mosaic);
  mosaic.convertTo(mosaic, CV_8U);
  sum.release();
  weight.release();
  // Its channels, and per pixel what the correlation's normalisation sums over.
  std::vector<cv::Mat> ch = CoarseChannels(mosaic, known, o_.channels, ok);
  RemoveMean(&ch, *ok);
  s1_ = cv::Mat::zeros(size_, CV_32F);
  s2_ = cv::Mat::zeros(size_, CV_32F);
  for (const auto& p : ch) {
    s1_ += p;
    s2_ += p.mul(p);
  }
  s0_ = *ok / 255;
  s0_.convertTo(s0_, CV_32F);
  return ch;
}

void TemplateSearch::MapCells(const SearchGrid& grid, const cv::Mat& ok) {
  // Each map pixel's cell: exact on a lattice of 8 px, interpolated between (over 8 px the
  // local frame's meridians bend by far less than a cell).
  constexpr int kStep = 8;
  const int lw = size_.width / kStep + 2, lh = size_.height / kStep + 2;
  cv::Mat lat(lh, lw, CV_64F), lon(lh, lw, CV_64F);
  for (int j = 0; j < lh; ++j) {
    for (int i = 0; i < lw; ++i) {
      const Eigen::Vector2d ne = PixelToNe({double(i * kStep), double(j * kStep)});
      const common::Geodetic q = local_->FromNed({ne.x(), ne.y(), 0});
      lat.at<double>(j, i) = common::RadToDeg(q.lat);
      lon.at<double>(j, i) = common::RadToDeg(q.lon);
    }
  }
  cell_of_.create(size_, CV_32S);
  std::vector<bool> mapped(size_t(grid.size()), false);
  for (int v = 0; v < size_.height; ++v) {
    const int j = v / kStep;
    const double fy = double(v % kStep) / kStep;
    for (int u = 0; u < size_.width; ++u) {
      const int i = u / kStep;
      const double fx = double(u % kStep) / kStep;
      auto bil = [&](const cv::Mat& m) {
        return (1 - fy) * ((1 - fx) * m.at<double>(j, i) + fx * m.at<double>(j, i + 1)) +
               fy * ((1 - fx) * m.at<double>(j + 1, i) + fx * m.at<double>(j + 1, i + 1));
      };
      const int cell = grid.CellOf(bil(lat), bil(lon));
      cell_of_.at<int>(v, u) = cell;
      if (cell >= 0 && ok.at<uint8_t>(v, u)) mapped[size_t(cell)] = true;
    }
  }
  unmapped_ = double(std::count(mapped.begin(), mapped.end(), false)) / grid.size();
}

void TemplateSearch::BuildBlocks(const SearchGrid& grid, const std::vector<cv::Mat>& ch,
                                 const cv::Mat& ok, const common::PinholeIntrinsics& camera,
                                 double agl_m) {
  // Blocks: each covers B x B shifts; its spectra hold the map over the shifts and the largest
  // frame beyond them. The largest frame: the footprint's diagonal, banked, at the map's
  // pixel size.
  const double diag = agl_m * std::hypot(camera.width / camera.fx, camera.height / camera.fy);
  apron_ = std::clamp(int(std::ceil(1.5 * diag / gsd_)) + 4, 16, 512);
  const int B = std::max(64, o_.block_px);
  n_ = cv::getOptimalDFTSize(B + apron_);
  const int N = n_;
  const cv::Rect whole(cv::Point(0, 0), size_);
  for (int oy = -apron_; oy < size_.height; oy += B) {
    for (int ox = -apron_; ox < size_.width; ox += B) {
      Block b;
      b.origin = {ox, oy};
      const cv::Rect region = cv::Rect(ox, oy, N, N) & whole;
      if (region.empty() || cv::countNonZero(ok(region)) == 0) continue;
      for (const auto& p : ch) {
        cv::Mat padded = cv::Mat::zeros(N, N, CV_32F), spec;
        p(region).copyTo(padded(region - b.origin));
        cv::dft(padded, spec, 0, region.y - oy + region.height);
        b.spectrum.push_back(std::move(spec));
      }
      std::vector<bool> in(size_t(grid.size()), false);
      for (int v = region.y; v < region.y + region.height; ++v) {
        const int* c = cell_of_.ptr<int>(v);
        for (int u = region.x; u < region.x + region.width; ++u) {
          if (c[u] >= 0 && !in[size_t(c[u])]) in[size_t(c[u])] = true, b.cells.push_back(c[u]);
        }
      }
      blocks_.push_back(std::move(b));
    }
  }
}

void TemplateSearch::BoundCells(const SearchGrid& grid) {
  // Cells' bounds in the local frame (Observe, Restart).
  for (int c = 0; c < grid.size(); ++c) {
    const auto bb = grid.Bounds(c);
    const Eigen::Vector2d lo =
        local_->ToNed({common::DegToRad(bb.min_lat), common::DegToRad(bb.min_lon), 0}).head<2>();
    const Eigen::Vector2d hi =
        local_->ToNed({common::DegToRad(bb.max_lat), common::DegToRad(bb.max_lon), 0}).head<2>();
    cell_lo_.push_back(lo);
    cell_hi_.push_back(hi);
  }
}

size_t TemplateSearch::memory_bytes() const {
  size_t n = (s0_.total() + s1_.total() + s2_.total() + cell_of_.total()) * 4;
  for (const auto& b : blocks_) n += b.spectrum.size() * size_t(n_) * size_t(n_) * 4;
  return n;
}

// The frame as the map sees it: rectified onto the map's grid around the image centre, its
// channels' spectra (normalised), and where the image centre and the body's nadir fall in its
// window of w x h map pixels.
struct TemplateSearch::FrameWindow {
  std::vector<cv::Mat> spectra;
  int w = 0, h = 0;
  Eigen::Vector2d cofs, bofs;
};

// Per cell, the best normalised correlation over its shifts and where; a sample of all of them
// (for their robust spread); the blocks correlated.
struct TemplateSearch::CellScores {
  std::vector<double> best;
  std::vector<cv::Point> best_at;
  std::vector<double> sample;
  int blocks = 0;
};

common::StatusOr<TemplateSearchStep> TemplateSearch::Step(
    const cv::Mat& grey, const common::PinholeIntrinsics& camera, const common::CameraMount& mount,
    const common::Geodetic& body, const common::Attitude& attitude, double delta_n_m,
    double delta_e_m, double var_n_m2, double var_e_m2) {
  const common::Stopwatch clock;
  TemplateSearchStep out;
  NAVMARK_RETURN_IF_ERROR(filter_.Predict(delta_n_m, delta_e_m, var_n_m2, var_e_m2));
  out.peak = filter_.Peak();
  out.peak_mass = filter_.PeakMass();
  const double agl = body.height - terrain_h_;
  if (grey.empty() || grey.type() != CV_8U) {
    return common::InvalidArgument("the search needs an 8-bit grey frame");
  }
  if (!(agl > 1)) return out;  // below the map's ground: nothing to correlate
  const std::optional<FrameWindow> win =
      Window(grey, camera, mount, body, attitude, agl, clock, &out);
  if (!win) return out;  // no evidence: the posterior only moved
  const CellScores scores = Correlate(*win);
  out.blocks = scores.blocks;
  if (scores.sample.size() < 16) {
    out.likelihood_ms = clock.Ms();
    return out;
  }
  std::vector<double> z, lik;
  out.cells = Likelihoods(scores, &z, &lik);
  NAVMARK_RETURN_IF_ERROR(filter_.Update(lik, o_.floor));
  out.peak = filter_.Peak();
  out.peak_mass = filter_.PeakMass();
  out.likelihood_ms = clock.Ms();
  if (scores.best[size_t(out.peak)] <= -1e29) return out;
  out.peak_z = z[size_t(out.peak)];
  const cv::Point s = scores.best_at[size_t(out.peak)];
  out.has_candidate = true;
  auto geodetic = [&](const Eigen::Vector2d& px) {
    const Eigen::Vector2d ne = PixelToNe(px);
    return local_->FromNed({ne.x(), ne.y(), 0});
  };
  const common::Geodetic bq = geodetic(Eigen::Vector2d(s.x, s.y) + win->bofs);
  const common::Geodetic cq = geodetic(Eigen::Vector2d(s.x, s.y) + win->cofs);
  out.body_lat_deg = common::RadToDeg(bq.lat), out.body_lon_deg = common::RadToDeg(bq.lon);
  out.centre_lat_deg = common::RadToDeg(cq.lat), out.centre_lon_deg = common::RadToDeg(cq.lon);
  return out;
}

std::optional<TemplateSearch::FrameWindow> TemplateSearch::Window(
    const cv::Mat& grey, const common::PinholeIntrinsics& camera, const common::CameraMount& mount,
    const common::Geodetic& body, const common::Attitude& attitude, double agl,
    const common::Stopwatch& clock, TemplateSearchStep* out) const {
  // The frame shrunk towards twice the map's resolution first, so that resampling it onto the
  // coarse grid does not alias.
  common::PinholeIntrinsics k = camera;
  cv::Mat frame = grey;
  const double f = gsd_ / (agl / camera.fx) / 2;
  if (f > 1.25) {
    cv::resize(grey, frame,
               cv::Size(std::max(8, int(std::lround(grey.cols / f))),
                        std::max(8, int(std::lround(grey.rows / f)))),
               0, 0, cv::INTER_AREA);
    const double sx = double(frame.cols) / grey.cols, sy = double(frame.rows) / grey.rows;
    k.fx *= sx, k.fy *= sy;
    k.cx = (k.cx + 0.5) * sx - 0.5, k.cy = (k.cy + 0.5) * sy - 0.5;
    k.width = frame.cols, k.height = frame.rows;
  }
  // The camera in the local NED frame at the body's nadir on the ellipsoid (as fine tracking).
  const common::CameraPose cam = common::CameraPoseFromBody(body, attitude, mount);
  const common::Geodetic origin{body.lat, body.lon, 0};
  const Eigen::Matrix3d R = common::EcefToNedAt(origin);
  match::FrameGeometry geo{k, cam.R_cam_ecef.transpose() * R.transpose(),
                           R * (cam.center_ecef - common::GeodeticToEcef(origin))};
  match::RectificationOptions ro;
  ro.gsd_m = gsd_;
  ro.max_off_nadir_deg = o_.max_off_nadir_deg;
  ro.max_side_px = 4 * apron_;
  auto rect = match::GroundRectification::Create(frame, geo, -terrain_h_, ro);
  if (!rect.ok()) return std::nullopt;  // the frame sees no ground
  const auto uvc = rect->PixelToGrid({(k.width - 1) / 2.0, (k.height - 1) / 2.0});
  if (!uvc) return std::nullopt;
  const Eigen::Vector3d g00 = rect->GridToLocal({0, 0});
  const Eigen::Vector2d uvb(-g00.y() / gsd_, g00.x() / gsd_);  // the body's nadir
  cv::Mat ok;
  std::vector<cv::Mat> ch = CoarseChannels(rect->image(), rect->valid(), o_.channels, &ok);
  // The frame: the channels' bounding box, at most the apron, around the image centre.
  cv::Rect crop = cv::boundingRect(ok);
  const cv::Rect cap(int(uvc->x()) - apron_ / 2, int(uvc->y()) - apron_ / 2, apron_, apron_);
  crop &= cap;
  if (crop.width < 8 || crop.height < 8) return std::nullopt;
  for (auto& p : ch) p = p(crop).clone();
  ok = ok(crop).clone();
  // Cloud, haze, water: the channels' mean length per pixel (near 1 where the ground has edges,
  // near 0 where only noise varies) says the frame holds no evidence, and the posterior only
  // moves; correlating noise would shake it.
  {
    cv::Mat len = ch[0].mul(ch[0]);
    for (int c = 1; c < kC; ++c) len += ch[size_t(c)].mul(ch[size_t(c)]);
    cv::sqrt(len, len);
    const int n = cv::countNonZero(ok);
    out->structure = n > 0 ? cv::sum(len)[0] / n : 0;
    if (out->structure < o_.min_structure) {
      out->likelihood_ms = clock.Ms();
      return std::nullopt;
    }
  }
  RemoveMean(&ch, ok);
  double n2 = 0;
  for (const auto& p : ch) n2 += p.dot(p);
  if (!(n2 > 1e-9)) return std::nullopt;  // featureless (cloud, water): no evidence
  FrameWindow win;
  win.w = crop.width, win.h = crop.height;
  const int N = n_;
  for (auto& p : ch) {
    p /= std::sqrt(n2);
    cv::Mat padded = cv::Mat::zeros(N, N, CV_32F), spec;
    p.copyTo(padded(cv::Rect(0, 0, win.w, win.h)));
    cv::dft(padded, spec, 0, win.h);
    win.spectra.push_back(std::move(spec));
  }
  win.cofs = *uvc - Eigen::Vector2d(crop.x, crop.y);
  win.bofs = uvb - Eigen::Vector2d(crop.x, crop.y);
  return win;
}

TemplateSearch::CellScores TemplateSearch::Correlate(const FrameWindow& win) const {
  const int w = win.w, h = win.h, N = n_, B = std::max(64, o_.block_px);
  const cv::Point cpx(int(std::lround(win.cofs.x())), int(std::lround(win.cofs.y())));
  const double nwin = double(w) * h;
  // Only the blocks that can put the image centre in a cell of some posterior support.
  const std::vector<double>& post = filter_.posterior();
  const double thr = o_.support * *std::max_element(post.begin(), post.end());
  const int cells = int(post.size());
  CellScores sc;
  sc.best.assign(size_t(cells), -1e30);
  sc.best_at.resize(size_t(cells));
  const cv::Rect whole(cv::Point(0, 0), size_);
  // Per block, reused from block to block (the integrals' inputs are the same size for all).
  cv::Mat acc(N, N, CV_32F), prod, corr, i0, i1, i2;
  cv::Mat z0(B + h, B + w, CV_32F), z1(B + h, B + w, CV_32F), z2(B + h, B + w, CV_32F);
  for (const Block& b : blocks_) {
    if (std::none_of(b.cells.begin(), b.cells.end(),
                     [&](int c) { return post[size_t(c)] >= thr; })) {
      continue;
    }
    ++sc.blocks;
    acc.setTo(0);
    for (int c = 0; c < kC; ++c) {
      cv::mulSpectrums(b.spectrum[size_t(c)], win.spectra[size_t(c)], prod, 0, /*conjB=*/true);
      acc += prod;
    }
    cv::dft(acc, corr, cv::DFT_INVERSE | cv::DFT_REAL_OUTPUT | cv::DFT_SCALE, B);
    // The map's energy and known share under the frame's box at each shift (integral images
    // over the block's shifts and the frame beyond them).
    const cv::Rect span(b.origin, cv::Size(B + w, B + h));
    const cv::Rect in = span & whole;
    if (in.empty()) continue;
    z0.setTo(0);
    z1.setTo(0);
    z2.setTo(0);
    s0_(in).copyTo(z0(in - b.origin));
    s1_(in).copyTo(z1(in - b.origin));
    s2_(in).copyTo(z2(in - b.origin));
    cv::integral(z0, i0, CV_64F);
    cv::integral(z1, i1, CV_64F);
    cv::integral(z2, i2, CV_64F);
    auto box = [&](const cv::Mat& ii, int x, int y) {
      return ii.at<double>(y + h, x + w) - ii.at<double>(y, x + w) - ii.at<double>(y + h, x) +
             ii.at<double>(y, x);
    };
    for (int ty = 0; ty < B; ++ty) {
      const int cy = b.origin.y + ty + cpx.y;
      if (cy < 0 || cy >= size_.height) continue;
      const float* cr = corr.ptr<float>(ty);
      const int* cellrow = cell_of_.ptr<int>(cy);
      for (int tx = 0; tx < B; ++tx) {
        const int cx = b.origin.x + tx + cpx.x;
        if (cx < 0 || cx >= size_.width) continue;
        const int cell = cellrow[cx];
        if (cell < 0 || post[size_t(cell)] < thr) continue;
        // The NCC of a window partly off the map (uncached, or without templates: water)
        // is scaled by its known share, as if the unknown part were uncorrelated: that evens
        // out the noise of fewer pixels. At least a tenth of it must be known (a coast, the
        // edge of the cache).
        const double known = box(i0, tx, ty);
        if (known < o_.min_known * nwin) continue;
        const double s1 = box(i1, tx, ty), s2 = box(i2, tx, ty);
        const double var = s2 - s1 * s1 / (nwin * kC);
        if (!(var > 1e-9)) continue;
        const double ncc = cr[tx] / std::sqrt(var) * std::sqrt(known / nwin);
        if (((tx ^ ty) & 7) == 0) sc.sample.push_back(ncc);
        if (ncc > sc.best[size_t(cell)]) {
          sc.best[size_t(cell)] = ncc;
          sc.best_at[size_t(cell)] = {b.origin.x + tx, b.origin.y + ty};
        }
      }
    }
  }
  return sc;
}

int TemplateSearch::Likelihoods(const CellScores& sc, std::vector<double>* z,
                                std::vector<double>* lik) const {
  // Each scored cell's best NCC as a z-score against the robust spread (median, MAD) of all
  // the sampled shifts; its likelihood exp(kappa (z - zmax)), floored.
  std::vector<double> sample = sc.sample;
  const double med = Median(sample);
  for (double& v : sample) v = std::abs(v - med);
  const double sigma = std::max(1e-6, 1.4826 * Median(sample));
  const int cells = int(sc.best.size());
  double zmax = -1e30;
  int scored_cells = 0;
  z->assign(size_t(cells), 0);
  for (int c = 0; c < cells; ++c) {
    if (sc.best[size_t(c)] <= -1e29) continue;
    (*z)[size_t(c)] = (sc.best[size_t(c)] - med) / sigma;
    zmax = std::max(zmax, (*z)[size_t(c)]);
    ++scored_cells;
  }
  lik->assign(size_t(cells), 0);
  std::vector<double> scored;
  for (int c = 0; c < cells; ++c) {
    if (sc.best[size_t(c)] <= -1e29) continue;
    (*lik)[size_t(c)] = std::max(o_.floor, std::exp(o_.kappa * ((*z)[size_t(c)] - zmax)));
    scored.push_back((*lik)[size_t(c)]);
  }
  // Cells without a score (no map, or negligible) are left as they are.
  const double neutral = Median(scored);
  for (int c = 0; c < cells; ++c) {
    if (sc.best[size_t(c)] <= -1e29) (*lik)[size_t(c)] = neutral;
  }
  return scored_cells;
}

void TemplateSearch::Gaussian(double lat_deg, double lon_deg, double sn, double se, double floor,
                              bool multiply) {
  const Eigen::Vector2d m =
      local_->ToNed({common::DegToRad(lat_deg), common::DegToRad(lon_deg), 0}).head<2>();
  // A cell's likelihood: the Gaussian's mass over the cell (north and east apart), so that a
  // position near a cell's edge still picks its own cell.
  auto mass = [](double lo, double hi, double mean, double sigma) {
    const double k = 1 / (std::sqrt(2.0) * std::max(sigma, 1e-3));
    return 0.5 * (std::erf((hi - mean) * k) - std::erf((lo - mean) * k));
  };
  std::vector<double> lik(cell_lo_.size());
  for (size_t c = 0; c < lik.size(); ++c) {
    lik[c] = std::max(floor, mass(cell_lo_[c].x(), cell_hi_[c].x(), m.x(), sn) *
                                 mass(cell_lo_[c].y(), cell_hi_[c].y(), m.y(), se));
  }
  if (!multiply) filter_ = HistogramFilter(filter_.grid());
  (void)filter_.Update(lik, floor);
}

void TemplateSearch::Observe(double lat_deg, double lon_deg, double sigma_m, double floor) {
  Gaussian(lat_deg, lon_deg, sigma_m, sigma_m, floor, true);
}

void TemplateSearch::Restart(double lat_deg, double lon_deg, double sigma_n_m, double sigma_e_m,
                             double floor) {
  Gaussian(lat_deg, lon_deg, sigma_n_m, sigma_e_m, floor, false);
}

}  // namespace navmark::client::search
