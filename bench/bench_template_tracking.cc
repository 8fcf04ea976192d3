// Fine tracking per frame on one core with template landmarks against keypoint landmarks, on
// the same frames in one run (issue: across years and in turns, <= 50 ms per frame after
// feature extraction). The database is cut from one orthoimage (say naip_2012.tif) as ingest
// cuts it, BRISK keypoints and 32 x 32 templates; the frames are rendered from another (say
// naip_2014.tif: another year) with sensor change, level and in a bank, from poses around the
// image centre, with the INS prior 30 m and 0.1 degree off (--attitude-sigma). Templates are
// correlated on both channel descriptors (features/channel_kind.h: CFOG and the double-angle
// orientation), so that their cost and accuracy stand side by side on the same frames. Reports the
// median time per stage, fixes, the error and its mean per axis (a bias: in a bank, one along the
// line of sight is a scale the matches share), the estimated attitude's error (mean per axis, a
// bias, and RMS; issue "The pose under a real INS" asks <= 0.05 deg), the inliers' mean offset in
// the frame from where the true pose projects their landmarks, and the database's bytes
// per km^2 and per 20 km corridor. The landmarks lie at the terrain's height under each (480 m
// MSL plus the geoid there), as ingest puts them and the renderer's ground lies.
//
//   build/bin/bench_template_tracking naip_2012.tif naip_2014.tif --band 4
#include <gdal_priv.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/core/utility.hpp>
#include <random>

#include "bench_support.h"
#include "client/match/keypoints.h"
#include "client/match/template_channel_cache.h"
#include "client/track/fine_tracker.h"
#include "client/track/template_tracker.h"
#include "common/camera_pose.h"
#include "common/stopwatch.h"
#include "features/feature_detector.h"
#include "features/template_patch.h"
#include "geodata/image_source.h"
#include "geodata/raster_georef.h"
#include "sim/appearance.h"
#include "sim/renderer.h"

using namespace navmark;

namespace {

struct Options {
  std::string db_image, flight_image;
  int band = 0, frames = 24;
  double agl = 1500, fx = 375, bank_deg = 28;
  int width = 640, height = 480;
  double attitude_sigma_deg = 0.1;  // the prior's attitude: this far off at most, and its sigma
  double rematch_attitude_deg = client::track::TrackerOptions{}.rematch_attitude_deg;
};

struct Database {
  client::match::Landmarks brisk, templates;
  double area_km2 = 0;
  size_t brisk_bytes = 0, template_bytes = 0;  // on the wire: descriptor + ~48 B of columns
};

// One kind's landmarks, placed through the georeference as ingest places them: each at the
// terrain's height under it (a constant MSL height plus the geoid's undulation there, eq. 74),
// as the renderer's ground lies.
client::match::Landmarks Place(const std::vector<cv::KeyPoint>& kps, const cv::Mat& desc,
                               const geodata::RasterGeoreference& geo, double gsd,
                               const sim::Terrain& terrain) {
  std::vector<double> x, y;
  for (const auto& k : kps) x.push_back(k.pt.x + 0.5), y.push_back(k.pt.y + 0.5);
  bench::Check(geo.PixelToLonLat(x, y), "place the landmarks");
  v1::LandmarkColumns cols;
  for (size_t i = 0; i < kps.size(); ++i) {
    cols.add_id(int64_t(i) + 1);
    cols.add_lon_deg(x[i]);
    cols.add_lat_deg(y[i]);
    cols.add_height_m(terrain.HeightAt(y[i], x[i]));
    cols.add_abs_scale_m(float(kps[i].size * gsd));
    cols.add_orientation_deg(0);
    cols.add_response(kps[i].response);
    cols.add_sigma_h_m(float(0.5 * gsd));
    cols.add_sigma_v_m(5);
  }
  cols.set_descriptor_bytes(uint32_t(desc.cols * desc.elemSize()));
  cols.mutable_descriptors()->assign(reinterpret_cast<const char*>(desc.data),
                                     desc.total() * desc.elemSize());
  client::match::Landmarks lm;
  bench::Check(lm.Append(cols), "landmarks");
  return lm;
}

Database Build(const Options& o, const sim::Terrain& terrain) {
  GDALAllRegister();
  GDALDataset* ds = static_cast<GDALDataset*>(GDALOpen(o.db_image.c_str(), GA_ReadOnly));
  if (!ds) bench::Check(common::NotFound("cannot open " + o.db_image), "database image");
  auto geo = geodata::RasterGeoreference::FromDataset(*ds, o.db_image);
  bench::Check(geo.status(), "georeference");
  auto src = geodata::ImageSource::Open(*ds, o.band, o.db_image);
  bench::Check(src.status(), "band");
  cv::Mat grey, mask;
  bench::Check(src->Read({0, 0, geo->width(), geo->height()}, &grey, &mask), "read");
  auto gsd = geo->GsdAt(geo->width() / 2.0, geo->height() / 2.0);
  bench::Check(gsd.status(), "gsd");
  Database db;
  db.area_km2 = geo->width() * geo->height() * *gsd * *gsd / 1e6;
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc;
  auto brisk = features::FeatureDetector::Create(common::DescriptorKind::kBrisk, 0);
  bench::Check(brisk.status(), "brisk");
  bench::Check(brisk->DetectAndDescribe(grey, mask, &kps, &desc), "detect");
  db.brisk = Place(kps, desc, *geo, *gsd, terrain);
  db.brisk_bytes = kps.size() * (64 + 48);
  bench::Check(features::ExtractTemplates(grey, mask, *gsd, {}, &kps, &desc), "templates");
  db.templates = Place(kps, desc, *geo, *gsd, terrain);
  db.template_bytes = kps.size() * (1024 + 48);
  GDALClose(ds);
  std::printf("database %s (%s): %zu BRISK landmarks, %zu templates over %.1f km^2\n",
              o.db_image.c_str(), src->description().c_str(), db.brisk.size(), db.templates.size(),
              db.area_km2);
  return db;
}

struct Stage {
  std::vector<double> extract, track;
  int fixes = 0, frames = 0;
  std::vector<double> err;
  Eigen::Vector3d err_sum = Eigen::Vector3d::Zero();  // north, east, down
  // The estimated attitude's error, roll, pitch, yaw (deg): summed and squared.
  Eigen::Vector3d att_sum = Eigen::Vector3d::Zero(), att_sq = Eigen::Vector3d::Zero();
  // Each inlier's place in the frame minus where the true pose projects its landmark (px).
  Eigen::Vector2d offset_sum = Eigen::Vector2d::Zero();
  int offsets = 0;
};

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app("fine tracking per frame: templates against BRISK keypoints, same frames");
  app.add_option("database_image", o.db_image, "orthoimage the database is cut from")->required();
  app.add_option("flight_image", o.flight_image, "orthoimage the frames are rendered from")
      ->required();
  app.add_option("--band", o.band, "band of both images (default: as ingest chooses)");
  app.add_option("--frames", o.frames, "frames per attitude (level, banked)");
  app.add_option("--agl", o.agl, "height above the ground, m");
  app.add_option("--fx", o.fx, "focal length, px");
  app.add_option("--bank", o.bank_deg, "roll of the banked frames, degrees");
  app.add_option("--attitude-sigma", o.attitude_sigma_deg,
                 "the INS attitude's sigma, deg: the prior's attitude is up to this far off per "
                 "axis (uniform)");
  app.add_option("--rematch-attitude", o.rematch_attitude_deg,
                 "a fix this far from the prior's attitude (deg) is matched again where it puts "
                 "the landmarks (0: never)");
  CLI11_PARSE(app, argc, argv);
  cv::setNumThreads(1);
  auto geoid = sim::LoadGeoid();
  bench::Check(geoid.status(), "geoid");
  const sim::PlaneTerrain terrain(480, *geoid);
  auto ortho = sim::Orthoimage::Open(o.flight_image, o.band);
  bench::Check(ortho.status(), "flight image");
  auto centre = (*ortho)->LatLonOf((*ortho)->width() / 2.0, (*ortho)->height() / 2.0);
  bench::Check(centre.status(), "centre");
  const double ground = terrain.HeightAt(centre->x(), centre->y());
  const Database db = Build(o, terrain);
  std::printf("frames of %s (%s), %dx%d px, fx %.0f, %.0f m above the ground\n",
              o.flight_image.c_str(), (*ortho)->band_description().c_str(), o.width, o.height, o.fx,
              o.agl);
  std::printf("%s\n\n", bench::MachineLine().c_str());

  const auto cam = common::PinholeIntrinsics::Centred(o.width, o.height, o.fx);
  const common::CameraMount mount = common::CameraMount::Downward(0);
  const sim::Renderer renderer(**ortho, terrain, cam);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  // [attitude][kind]: 0 level, 1 banked; 0 BRISK, 1 templates on CFOG, 2 on the orientation.
  constexpr int kKinds = 3;
  const features::ChannelKind channel_of[kKinds] = {features::ChannelKind::kCfog,
                                                    features::ChannelKind::kCfog,
                                                    features::ChannelKind::kOrientation};
  Stage st[2][kKinds];
  client::match::TemplateChannelCache channels[kKinds];
  for (int a = 0; a < 2; ++a) {
    for (int f = 0; f < o.frames; ++f) {
      // Along a line east through the centre, 60 m apart.
      const common::Geodetic c{common::DegToRad(centre->x()), common::DegToRad(centre->y()), 0};
      common::Geodetic truth = common::LocalNed(c).FromNed({0, (f - o.frames / 2) * 60.0, 0});
      truth.height = ground + o.agl;
      const common::Attitude att{common::DegToRad(a ? o.bank_deg : 1.0), common::DegToRad(-1),
                                 common::DegToRad(90)};
      sim::Appearance look;
      look.blur_sigma_px = 0.7;
      look.noise_sigma = 2;
      look.gain = 1.1;
      look.jpeg_quality = 90;
      const cv::Mat grey = sim::ApplyAppearance(
          renderer.Render(common::CameraPoseFromBody(truth, att, mount)), look, uint64_t(f));
      client::track::PosePrior prior;
      prior.body = common::LocalNed(truth).FromNed({30 * u(rng), 30 * u(rng), 3 * u(rng)});
      const double sa = o.attitude_sigma_deg;
      prior.attitude = {att.roll + common::DegToRad(sa * u(rng)),
                        att.pitch + common::DegToRad(sa * u(rng)),
                        att.yaw + common::DegToRad(sa * u(rng))};
      prior.cov_ned = Eigen::Vector3d(900, 900, 100).asDiagonal();
      prior.attitude_sigma_rad = common::DegToRad(sa);
      client::track::TrackerOptions tracker;
      tracker.rematch_attitude_deg = o.rematch_attitude_deg;
      for (int kind = 0; kind < kKinds; ++kind) {
        Stage& s = st[a][kind];
        ++s.frames;
        common::Stopwatch t_ex;
        client::track::TrackResult r;
        if (kind == 0) {
          auto ff = features::DetectFrameFeatures(grey, common::DescriptorKind::kBrisk);
          bench::Check(ff.status(), "frame features");
          const auto ik = client::match::StrongestKeypoints(ff->keypoints, ff->descriptors, 5000);
          s.extract.push_back(t_ex.Ms());
          common::Stopwatch t;
          r = client::track::TrackFrame(ik, db.brisk, cam, mount, prior, tracker);
          s.track.push_back(t.Ms());
        } else {
          s.extract.push_back(0);
          client::track::TemplateTrackerOptions to;
          to.channels = channel_of[kind];
          common::Stopwatch t;
          r = client::track::TrackFrameByTemplates(grey, db.templates, cam, mount, prior, tracker,
                                                   to, &channels[kind]);
          s.track.push_back(t.Ms());
        }
        if (r.fix) {
          ++s.fixes;
          const Eigen::Vector3d e = common::LocalNed(truth).ToNed(r.body);
          s.err.push_back(e.norm());
          s.err_sum += e;
          const Eigen::Vector3d ea(common::RadToDeg(common::WrapPi(r.attitude.roll - att.roll)),
                                   common::RadToDeg(r.attitude.pitch - att.pitch),
                                   common::RadToDeg(common::WrapPi(r.attitude.yaw - att.yaw)));
          s.att_sum += ea;
          s.att_sq += ea.cwiseAbs2();
          const common::CameraPose true_pose = common::CameraPoseFromBody(truth, att, mount);
          for (size_t q = 0; q < r.inlier_pixels.size(); ++q) {
            const auto seen = common::ProjectEcef(true_pose, cam, r.inlier_ecef[q]);
            if (!seen) continue;
            s.offset_sum += r.inlier_pixels[q] - *seen;
            ++s.offsets;
          }
        }
      }
      std::fprintf(stderr, "frame %d/%d\r", a * o.frames + f + 1, 2 * o.frames);
    }
  }
  std::printf("%-38s %10s %10s %9s %9s %9s  %-22s %-18s %s\n", "median over frames, one core",
              "extract ms", "track ms", "fixes", "RSS p50 m", "p95 m", "mean N / E / D m",
              "attitude mean mdeg", "RMS (roll / pitch / yaw)");
  const char* kinds[kKinds] = {"BRISK keypoints", "templates, cfog", "templates, orientation"};
  auto metres = [](std::vector<double> e, double q) {
    if (e.empty()) return std::string("-");
    std::sort(e.begin(), e.end());
    char b[32];
    std::snprintf(b, sizeof b, "%.2f", e[std::min(e.size() - 1, size_t(q * double(e.size())))]);
    return std::string(b);
  };
  for (int a = 0; a < 2; ++a) {
    for (int kind = 0; kind < kKinds; ++kind) {
      const Stage& s = st[a][kind];
      const std::string label = std::string(kinds[kind]) + (a ? ", banked" : ", level");
      const Eigen::Vector3d bias = s.err_sum / std::max(1, s.fixes);
      const int n = std::max(1, s.fixes);
      const Eigen::Vector3d att = 1e3 * s.att_sum / n;
      const Eigen::Vector3d rms = 1e3 * (s.att_sq / n).cwiseSqrt();
      std::printf(
          "%-38s %10.1f %10.1f %5d / %-2d %9s %9s  %+.2f / %+.2f / %+.2f    %+4.0f / %+4.0f / "
          "%+4.0f"
          "   %3.0f / %3.0f / %3.0f\n",
          label.c_str(), bench::Median(s.extract), bench::Median(s.track), s.fixes, s.frames,
          metres(s.err, 0.5).c_str(), metres(s.err, 0.95).c_str(), bias.x(), bias.y(), bias.z(),
          att.x(), att.y(), att.z(), rms.x(), rms.y(), rms.z());
    }
  }
  // A shift the matches share in the image is a rotation of the camera to the pose (in a bank,
  // roll), so a hundredth of a pixel here shows in the attitude columns.
  std::printf(
      "\ninliers' mean offset from where the true pose projects their landmarks, x / y px:");
  for (int a = 0; a < 2; ++a) {
    for (int kind = 0; kind < kKinds; ++kind) {
      const Stage& s = st[a][kind];
      const Eigen::Vector2d m = s.offset_sum / std::max(1, s.offsets);
      std::printf("%s %s%s %+.3f / %+.3f", kind || a ? "," : "", kinds[kind],
                  a ? " banked" : " level", m.x(), m.y());
    }
  }
  std::printf("\n");
  std::printf("\ntemplate time over BRISK time (tracking, level): cfog %.2f, orientation %.2f\n",
              bench::Median(st[0][1].track) / bench::Median(st[0][0].track),
              bench::Median(st[0][2].track) / bench::Median(st[0][0].track));
  std::printf("orientation time over cfog time (tracking, level): %.2f\n",
              bench::Median(st[0][2].track) / bench::Median(st[0][1].track));
  // A 20 km corridor as wide as the footprint (plus 3 sigma of 30 m each side).
  const double swath_km = (o.width * o.agl / o.fx + 180) / 1000;
  std::printf(
      "database per km^2: BRISK %.0f kB, templates %.0f kB; per 20 km corridor (%.1f km "
      "wide): BRISK %.1f MB, templates %.1f MB\n",
      db.brisk_bytes / db.area_km2 / 1e3, db.template_bytes / db.area_km2 / 1e3, swath_km,
      db.brisk_bytes / db.area_km2 * 20 * swath_km / 1e6,
      db.template_bytes / db.area_km2 * 20 * swath_km / 1e6);
  return 0;
}
