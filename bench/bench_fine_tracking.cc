// Fine tracking per frame on one core (issue goal: matching + RANSAC + refinement <= 30 ms for
// j = 5,000 keypoints and k = 10,000 BRISK landmarks), against the seed's way in the same run:
// OpenCV's brute-force 2-NN of every keypoint against every landmark. Also the accuracy of
// 3-DoF against 6-DoF on the same frames, with INS attitude noise, for the camera given
// (--fov 17 is the seed's narrow camera), and the attitude estimated with the robust
// refinement against least squares at the stated noise. No database: landmarks come from BRISK on a
// generated orthoimage, placed through its georeference as ingest does.
#include <gdal_priv.h>
#include <ogr_spatialref.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <opencv2/core/utility.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "bench_support.h"
#include "bench_texture.h"
#include "client/match/keypoints.h"
#include "client/track/fine_tracker.h"
#include "common/camera_footprint.h"
#include "common/camera_pose.h"
#include "common/stopwatch.h"
#include "features/feature_detector.h"
#include "geodata/raster_georef.h"
#include "sim/appearance.h"
#include "sim/renderer.h"

using namespace navmark;

namespace {

struct Options {
  int frames = 8, j = 5000, k = 10000, width = 1920, height = 1440;
  double fov = 60, agl = 1000, att_sigma_deg = 0.1;
};

// The world the frames are rendered from: an orthoimage at the camera's GSD, covering the
// footprint with room to fly, on a plane.
struct World {
  bench::TempFolder tmp;
  std::string ortho_path;
  cv::Mat texture;
  std::unique_ptr<sim::Orthoimage> ortho;
  std::unique_ptr<sim::PlaneTerrain> terrain;
  int side = 0;
};

common::PinholeIntrinsics Camera(const Options& o) {
  return common::PinholeIntrinsics::Centred(o.width, o.height,
                                            o.width / 2.0 / std::tan(o.fov * M_PI / 360));
}

void MakeWorld(const Options& o, double gsd, World* w) {
  w->side = int(std::ceil(1.6 * o.width));
  w->ortho_path = w->tmp.path() + "/ortho.tif";
  w->texture = bench::NoiseTexture(w->side, w->side, 3);
  if (!bench::WriteUtmGeoTiff(w->ortho_path, w->texture, gsd)) {
    bench::Check(common::Internal("cannot write the texture"), "world");
  }
  auto ortho = sim::Orthoimage::Open(w->ortho_path);
  auto geoid = sim::LoadGeoid();
  bench::Check(ortho.status(), "orthoimage");
  bench::Check(geoid.status(), "geoid");
  w->ortho = std::move(*ortho);
  w->terrain = std::make_unique<sim::PlaneTerrain>(480, *geoid);
}

// The database: BRISK on the orthoimage, the k strongest within the central footprint, placed
// through its georeference as ingest does.
client::match::Landmarks Database(const Options& o, double gsd, const World& w) {
  std::vector<cv::KeyPoint> okp;
  cv::Mat odesc;
  auto detector = features::FeatureDetector::Create(common::DescriptorKind::kBrisk, 0);
  bench::Check(detector.status(), "detector");
  bench::Check(detector->DetectAndDescribe(w.texture, cv::Mat(), &okp, &odesc), "detect");
  GDALDataset* ds = static_cast<GDALDataset*>(GDALOpen(w.ortho_path.c_str(), GA_ReadOnly));
  auto georef = geodata::RasterGeoreference::FromDataset(*ds, "ortho");
  GDALClose(ds);
  bench::Check(georef.status(), "georeference");
  std::vector<int> inside;
  for (size_t i = 0; i < okp.size(); ++i) {
    const double dx = okp[i].pt.x - w.side / 2.0, dy = okp[i].pt.y - w.side / 2.0;
    if (std::abs(dx) < 0.6 * o.width && std::abs(dy) < 0.6 * o.height) inside.push_back(int(i));
  }
  std::sort(inside.begin(), inside.end(),
            [&](int a, int b) { return okp[a].response > okp[b].response; });
  if (int(inside.size()) > o.k) inside.resize(o.k);
  navmark::v1::LandmarkColumns cols;
  std::vector<double> x, y;
  for (int i : inside) {
    x.push_back(okp[i].pt.x + 0.5);
    y.push_back(okp[i].pt.y + 0.5);
  }
  bench::Check(georef->PixelToLonLat(x, y), "place the landmarks");
  for (size_t n = 0; n < inside.size(); ++n) {
    const int i = inside[n];
    cols.add_id(int64_t(n) + 1);
    cols.add_lon_deg(x[n]);
    cols.add_lat_deg(y[n]);
    cols.add_height_m(w.terrain->HeightAt(y[n], x[n]));
    cols.add_abs_scale_m(okp[i].size * gsd);
    cols.add_orientation_deg(0);
    cols.add_response(okp[i].response);
    cols.add_sigma_h_m(float(0.5 * gsd));
    cols.add_sigma_v_m(1);
    cols.mutable_descriptors()->append(odesc.ptr<char>(i), odesc.cols);
  }
  cols.set_descriptor_bytes(odesc.cols);
  client::match::Landmarks lm;
  bench::Check(lm.Append(cols), "landmarks");
  return lm;
}

// Per-stage times and errors over the frames.
struct Measured {
  std::vector<double> extract, guided_match, guided_total, bf_match, ransac3, refine3, ransac6,
      refine6;
  std::vector<double> err3, err6;
  int fix3 = 0, fix6 = 0;
  // The attitude estimated (the default): the refinement robust with the residuals' noise
  // (now) against least squares at the stated noise (before), on the same frames.
  std::vector<double> refine_est, refine_ls, total_est, total_ls, err_est, err_ls;
};

// Frame f: rendered, described as the aircraft does, tracked 3-DoF and 6-DoF from a noisy INS
// prior, and matched by brute force as the baseline.
void MeasureFrame(int f, const Options& o, const common::PinholeIntrinsics& cam, double gsd,
                  const World& w, const client::match::Landmarks& lm, const cv::Mat& lm_desc,
                  std::mt19937_64& rng, std::normal_distribution<double>& N, Measured* m) {
  auto c = w.ortho->LatLonOf(w.side / 2.0, w.side / 2.0);
  const common::LocalNed ned({common::DegToRad(c->x()), common::DegToRad(c->y()), 0});
  common::Geodetic truth = ned.FromNed({(f - o.frames / 2.0) * 0.02 * o.width * gsd, 0, 0});
  truth.height =
      w.terrain->HeightAt(common::RadToDeg(truth.lat), common::RadToDeg(truth.lon)) + o.agl;
  const common::Attitude att{common::DegToRad(1.5 * N(rng)), common::DegToRad(1.5 * N(rng)),
                             common::DegToRad(360.0 * f / o.frames)};
  const auto mount = common::CameraMount::Downward(0);
  sim::Renderer r(*w.ortho, *w.terrain, cam);
  sim::Appearance a;
  a.blur_sigma_px = 0.6;
  a.noise_sigma = 2;
  const cv::Mat img =
      sim::ApplyAppearance(r.Render(common::CameraPoseFromBody(truth, att, mount)), a, f);
  auto ff = features::DetectFrameFeatures(img, common::DescriptorKind::kBrisk, o.j);
  bench::Check(ff.status(), "detect");
  m->extract.push_back(ff->extract_ms);
  const auto ik = client::match::StrongestKeypoints(ff->keypoints, ff->descriptors, size_t(o.j));
  client::track::PosePrior prior;
  prior.body = common::LocalNed(truth).FromNed({25 * N(rng), 25 * N(rng), 5 * N(rng)});
  const double s = common::DegToRad(o.att_sigma_deg);
  prior.attitude = {att.roll + s * N(rng), att.pitch + s * N(rng), att.yaw + s * N(rng)};
  prior.cov_ned = Eigen::Vector3d(900, 900, 100).asDiagonal();
  prior.attitude_sigma_rad = s;
  for (bool six : {false, true}) {
    client::track::TrackerOptions to;
    to.attitude = six ? client::track::AttitudeMode::kFree : client::track::AttitudeMode::kHold;
    const common::Stopwatch t1;
    const auto res = client::track::TrackFrame(ik, lm, cam, mount, prior, to);
    const double total = t1.Ms();
    const double e = common::LocalNed(truth).ToNed(res.body).norm();
    if (!six) {
      m->guided_match.push_back(res.match_ms);
      m->guided_total.push_back(total);
      m->ransac3.push_back(res.ransac_ms);
      m->refine3.push_back(res.refine_ms);
      if (res.fix) ++m->fix3, m->err3.push_back(e);
    } else {
      m->ransac6.push_back(res.ransac_ms);
      m->refine6.push_back(res.refine_ms);
      if (res.fix) ++m->fix6, m->err6.push_back(e);
    }
  }
  for (bool robust : {true, false}) {
    client::track::TrackerOptions to;
    if (!robust) to.cauchy_scale = 0, to.scale_noise_by_residuals = false;
    const common::Stopwatch t1;
    const auto res = client::track::TrackFrame(ik, lm, cam, mount, prior, to);
    const double total = t1.Ms();
    (robust ? m->refine_est : m->refine_ls).push_back(res.refine_ms);
    (robust ? m->total_est : m->total_ls).push_back(total);
    if (res.fix) {
      (robust ? m->err_est : m->err_ls).push_back(common::LocalNed(truth).ToNed(res.body).norm());
    }
  }
  // Baseline: every keypoint against every landmark with OpenCV's brute force.
  cv::Mat qdesc(int(ik.size()), ik.descriptor_bytes, CV_8U,
                const_cast<uint8_t*>(ik.descriptors.data()));
  const common::Stopwatch t2;
  std::vector<std::vector<cv::DMatch>> matches;
  cv::BFMatcher(cv::NORM_HAMMING).knnMatch(qdesc, lm_desc, matches, 2);
  m->bf_match.push_back(t2.Ms());
}

void PrintReport(const Options& o, const Measured& m) {
  auto p50 = [](const std::vector<double>& v) { return v.empty() ? 0.0 : bench::Median(v); };
  auto mean = [](const std::vector<double>& v) {
    return v.empty() ? 0.0 : std::accumulate(v.begin(), v.end(), 0.0) / v.size();
  };
  std::printf("%-48s %10s\n", "stage (median over frames, one core)", "ms");
  std::printf("%-48s %10.1f\n", "BRISK extraction (reported apart)", p50(m.extract));
  std::printf("%-48s %10.2f\n", "guided 2-NN matching (ours)", p50(m.guided_match));
  std::printf("%-48s %10.2f\n", "3-DoF LO-RANSAC", p50(m.ransac3));
  std::printf("%-48s %10.2f\n", "3-DoF refinement + covariance", p50(m.refine3));
  std::printf("%-48s %10.2f\n", "3-DoF total after extraction (goal <= 30)", p50(m.guided_total));
  std::printf("%-48s %10.2f\n", "6-DoF LO-RANSAC", p50(m.ransac6));
  std::printf("%-48s %10.2f\n", "6-DoF refinement + covariance", p50(m.refine6));
  std::printf("%-48s %10.2f\n", "estimated attitude: robust refinement (default)",
              p50(m.refine_est));
  std::printf("%-48s %10.2f\n", "  least squares, stated noise (before)", p50(m.refine_ls));
  std::printf("%-48s %10.2f\n", "estimated attitude: total after extraction", p50(m.total_est));
  std::printf("%-48s %10.2f\n", "  least squares, stated noise (before)", p50(m.total_ls));
  std::printf("%-48s %10.1f\n", "baseline: OpenCV brute-force 2-NN, all x all", p50(m.bf_match));
  std::printf("\nmatching speed-up over brute force: %.0fx\n",
              p50(m.bf_match) / std::max(1e-9, p50(m.guided_match)));
  std::printf(
      "fixes: 3-DoF %d/%d, 6-DoF %d/%d; mean 3-D error 3-DoF %.2f m, 6-DoF %.2f m "
      "(6-DoF / 3-DoF = %.1fx); attitude noise alone costs %.2f m\n",
      m.fix3, o.frames, m.fix6, o.frames, mean(m.err3), mean(m.err6),
      mean(m.err6) / std::max(1e-9, mean(m.err3)),
      o.agl * std::tan(common::DegToRad(o.att_sigma_deg)));
  std::printf(
      "attitude estimated: fixes %zu/%d robust, %zu/%d least squares; mean 3-D error %.2f m "
      "against %.2f m; refinement %.2fx, total %.2fx the least squares'\n",
      m.err_est.size(), o.frames, m.err_ls.size(), o.frames, mean(m.err_est), mean(m.err_ls),
      p50(m.refine_est) / std::max(1e-9, p50(m.refine_ls)),
      p50(m.total_est) / std::max(1e-9, p50(m.total_ls)));
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Per-frame fine-tracking time (one core) and 3-DoF vs 6-DoF accuracy."};
  Options o;
  app.add_option("--frames", o.frames, "frames to time");
  app.add_option("-j", o.j, "image keypoints per frame");
  app.add_option("-k", o.k, "landmarks loaded per frame");
  app.add_option("--fov", o.fov, "horizontal field of view (deg); 17 is the seed's camera");
  app.add_option("--width", o.width);
  app.add_option("--height", o.height);
  app.add_option("--agl", o.agl, "height above ground (m)");
  app.add_option("--attitude-sigma", o.att_sigma_deg, "INS attitude noise, deg per axis");
  CLI11_PARSE(app, argc, argv);
  cv::setNumThreads(1);  // one core, as the goal is stated

  const common::PinholeIntrinsics cam = Camera(o);
  auto gsd = common::NadirGsd(cam, o.agl);
  bench::Check(gsd.status(), "GSD");
  World w;
  MakeWorld(o, *gsd, &w);
  const client::match::Landmarks lm = Database(o, *gsd, w);
  cv::Mat lm_desc(int(lm.size()), lm.descriptor_bytes, CV_8U,
                  const_cast<uint8_t*>(lm.descriptors.data()));
  std::printf(
      "fine tracking benchmark, one core: %dx%d frames (%.1f Mpx), HFOV %.0f deg, GSD %.2f m, "
      "%d keypoints (j) against %zu BRISK landmarks (k), INS attitude noise %.2f deg\n%s\n\n",
      o.width, o.height, o.width * o.height / 1e6, o.fov, *gsd, o.j, lm.size(), o.att_sigma_deg,
      bench::MachineLine().c_str());
  std::mt19937_64 rng(7);
  std::normal_distribution<double> N(0, 1);
  Measured m;
  for (int f = 0; f < o.frames; ++f) {
    MeasureFrame(f, o, cam, *gsd, w, lm, lm_desc, rng, N, &m);
    std::fprintf(stderr, "frame %d/%d\r", f + 1, o.frames);
  }
  PrintReport(o, m);
  return 0;
}
