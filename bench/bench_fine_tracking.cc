// Fine tracking per frame on one core (issue goal: matching + RANSAC + refinement <= 30 ms for
// j = 5,000 keypoints and k = 10,000 BRISK landmarks), against the seed's way in the same run:
// OpenCV's brute-force 2-NN of every keypoint against every landmark. Also the accuracy of
// 3-DoF against 6-DoF on the same frames, with INS attitude noise, for the camera given
// (--fov 17 is the seed's narrow camera). No database: landmarks come from BRISK on a
// generated orthoimage, placed through its georeference as ingest does.
#include <gdal_priv.h>
#include <ogr_spatialref.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <opencv2/core/utility.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "bench_support.h"
#include "bench_texture.h"
#include "client/pose/fine_tracker.h"
#include "client/pose/keypoints.h"
#include "common/camera_pose.h"
#include "server/ingest/raster_georef.h"
#include "sim/appearance.h"
#include "sim/renderer.h"

using namespace navmark;
using Clock = std::chrono::steady_clock;

int main(int argc, char** argv) {
  CLI::App app{"Per-frame fine-tracking time (one core) and 3-DoF vs 6-DoF accuracy."};
  int frames = 8, j = 5000, k = 10000, width = 1920, height = 1440;
  double fov = 60, agl = 1000, att_sigma_deg = 0.1;
  app.add_option("--frames", frames, "frames to time");
  app.add_option("-j", j, "image keypoints per frame");
  app.add_option("-k", k, "landmarks loaded per frame");
  app.add_option("--fov", fov, "horizontal field of view (deg); 17 is the seed's camera");
  app.add_option("--width", width);
  app.add_option("--height", height);
  app.add_option("--agl", agl, "height above ground (m)");
  app.add_option("--attitude-sigma", att_sigma_deg, "INS attitude noise, deg per axis");
  CLI11_PARSE(app, argc, argv);
  cv::setNumThreads(1);  // one core, as the goal is stated

  common::PinholeIntrinsics cam;
  cam.width = width;
  cam.height = height;
  cam.fx = cam.fy = width / 2.0 / std::tan(fov * M_PI / 360);
  cam.cx = (width - 1) / 2.0;
  cam.cy = (height - 1) / 2.0;
  const double gsd = agl / cam.fx;
  // Orthoimage at the camera's GSD, covering the footprint with room to fly.
  const int side = int(std::ceil(1.6 * width * gsd / gsd));
  bench::TempFolder tmp;
  const std::string ortho_path = tmp.path() + "/ortho.tif";
  const cv::Mat tex = bench::NoiseTexture(side, side, 3);
  if (!bench::WriteUtmGeoTiff(ortho_path, tex, gsd))
    return std::fprintf(stderr, "cannot write texture\n"), 1;
  auto ortho = sim::Orthoimage::Open(ortho_path);
  auto geoid = sim::LoadGeoid();
  if (!ortho.ok() || !geoid.ok()) return std::fprintf(stderr, "setup failed\n"), 1;
  sim::PlaneTerrain terrain(480, *geoid);

  // The database: BRISK on the orthoimage, the k strongest within the central footprint.
  auto brisk = cv::BRISK::create();
  std::vector<cv::KeyPoint> okp;
  cv::Mat odesc;
  brisk->detectAndCompute(tex, cv::noArray(), okp, odesc);
  GDALDataset* ds = static_cast<GDALDataset*>(GDALOpen(ortho_path.c_str(), GA_ReadOnly));
  auto georef = server::ingest::RasterGeoreference::FromDataset(*ds, "ortho");
  GDALClose(ds);
  std::vector<int> inside;
  for (size_t i = 0; i < okp.size(); ++i) {
    const double dx = okp[i].pt.x - side / 2.0, dy = okp[i].pt.y - side / 2.0;
    if (std::abs(dx) < 0.6 * width && std::abs(dy) < 0.6 * height) inside.push_back(int(i));
  }
  std::sort(inside.begin(), inside.end(),
            [&](int a, int b) { return okp[a].response > okp[b].response; });
  if (int(inside.size()) > k) inside.resize(k);
  navmark::v1::LandmarkColumns cols;
  std::vector<double> x, y;
  for (int i : inside) {
    x.push_back(okp[i].pt.x + 0.5);
    y.push_back(okp[i].pt.y + 0.5);
  }
  if (!georef->PixelToLonLat(x, y).ok()) return 1;
  for (size_t n = 0; n < inside.size(); ++n) {
    const int i = inside[n];
    cols.add_id(int64_t(n) + 1);
    cols.add_lon_deg(x[n]);
    cols.add_lat_deg(y[n]);
    cols.add_height_m(terrain.HeightAt(y[n], x[n]));
    cols.add_abs_scale_m(okp[i].size * gsd);
    cols.add_orientation_deg(0);
    cols.add_response(okp[i].response);
    cols.add_sigma_h_m(float(0.5 * gsd));
    cols.add_sigma_v_m(1);
    cols.mutable_descriptors()->append(odesc.ptr<char>(i), odesc.cols);
  }
  cols.set_descriptor_bytes(odesc.cols);
  client::pose::Landmarks lm;
  if (!lm.Append(cols).ok()) return 1;
  cv::Mat lm_desc(int(lm.size()), lm.descriptor_bytes, CV_8U, lm.descriptors.data());

  std::printf(
      "fine tracking benchmark, one core: %dx%d frames (%.1f Mpx), HFOV %.0f deg, GSD %.2f m, "
      "%d keypoints (j) against %zu BRISK landmarks (k), INS attitude noise %.2f deg\n%s\n\n",
      width, height, width * height / 1e6, fov, gsd, j, lm.size(), att_sigma_deg,
      bench::MachineLine().c_str());
  auto c = (*ortho)->LatLonOf(side / 2.0, side / 2.0);
  std::mt19937_64 rng(7);
  std::normal_distribution<double> N(0, 1);
  std::vector<double> extract, guided_match, guided_total, bf_match, ransac3, refine3, ransac6,
      refine6;
  std::vector<double> err3, err6;
  int fix3 = 0, fix6 = 0;
  for (int f = 0; f < frames; ++f) {
    const common::LocalNed ned({common::DegToRad(c->x()), common::DegToRad(c->y()), 0});
    common::Geodetic truth = ned.FromNed({(f - frames / 2.0) * 0.02 * width * gsd, 0, 0});
    truth.height = terrain.HeightAt(common::RadToDeg(truth.lat), common::RadToDeg(truth.lon)) + agl;
    const common::Attitude att{common::DegToRad(1.5 * N(rng)), common::DegToRad(1.5 * N(rng)),
                               common::DegToRad(360.0 * f / frames)};
    const auto mount = common::CameraMount::Downward(0);
    sim::Renderer r(**ortho, terrain, cam);
    sim::Appearance a;
    a.blur_sigma_px = 0.6;
    a.noise_sigma = 2;
    const cv::Mat img =
        sim::ApplyAppearance(r.Render(common::CameraPoseFromBody(truth, att, mount)), a, f);
    const auto t0 = Clock::now();
    std::vector<cv::KeyPoint> kps;
    cv::Mat desc;
    brisk->detectAndCompute(img, cv::noArray(), kps, desc);
    extract.push_back(bench::MsSince(t0));
    const auto ik = client::pose::StrongestKeypoints(kps, desc, size_t(j));
    client::pose::PosePrior prior;
    prior.body = common::LocalNed(truth).FromNed({25 * N(rng), 25 * N(rng), 5 * N(rng)});
    const double s = common::DegToRad(att_sigma_deg);
    prior.attitude = {att.roll + s * N(rng), att.pitch + s * N(rng), att.yaw + s * N(rng)};
    prior.cov_ned = Eigen::Vector3d(900, 900, 100).asDiagonal();
    prior.attitude_sigma_rad = s;
    for (bool six : {false, true}) {
      client::pose::TrackerOptions o;
      o.six_dof = six;
      const auto t1 = Clock::now();
      const auto res = client::pose::TrackFrame(ik, lm, cam, mount, prior, o);
      const double total = bench::MsSince(t1);
      const double e = common::LocalNed(truth).ToNed(res.body).norm();
      if (!six) {
        guided_match.push_back(res.match_ms);
        guided_total.push_back(total);
        ransac3.push_back(res.ransac_ms);
        refine3.push_back(res.refine_ms);
        if (res.fix) ++fix3, err3.push_back(e);
      } else {
        ransac6.push_back(res.ransac_ms);
        refine6.push_back(res.refine_ms);
        if (res.fix) ++fix6, err6.push_back(e);
      }
    }
    // Baseline: every keypoint against every landmark with OpenCV's brute force.
    cv::Mat qdesc(int(ik.size()), ik.descriptor_bytes, CV_8U,
                  const_cast<uint8_t*>(ik.descriptors.data()));
    const auto t2 = Clock::now();
    std::vector<std::vector<cv::DMatch>> m;
    cv::BFMatcher(cv::NORM_HAMMING).knnMatch(qdesc, lm_desc, m, 2);
    bf_match.push_back(bench::MsSince(t2));
    std::fprintf(stderr, "frame %d/%d\r", f + 1, frames);
  }
  auto p50 = [](const std::vector<double>& v) { return v.empty() ? 0.0 : bench::Median(v); };
  auto mean = [](const std::vector<double>& v) {
    return v.empty() ? 0.0 : std::accumulate(v.begin(), v.end(), 0.0) / v.size();
  };
  std::printf("%-48s %10s\n", "stage (median over frames, one core)", "ms");
  std::printf("%-48s %10.1f\n", "BRISK extraction (reported apart)", p50(extract));
  std::printf("%-48s %10.2f\n", "guided 2-NN matching (ours)", p50(guided_match));
  std::printf("%-48s %10.2f\n", "3-DoF LO-RANSAC", p50(ransac3));
  std::printf("%-48s %10.2f\n", "3-DoF refinement + covariance", p50(refine3));
  std::printf("%-48s %10.2f\n", "3-DoF total after extraction (goal <= 30)", p50(guided_total));
  std::printf("%-48s %10.2f\n", "6-DoF LO-RANSAC", p50(ransac6));
  std::printf("%-48s %10.2f\n", "6-DoF refinement + covariance", p50(refine6));
  std::printf("%-48s %10.1f\n", "baseline: OpenCV brute-force 2-NN, all x all", p50(bf_match));
  std::printf("\nmatching speed-up over brute force: %.0fx\n",
              p50(bf_match) / std::max(1e-9, p50(guided_match)));
  std::printf(
      "fixes: 3-DoF %d/%d, 6-DoF %d/%d; mean 3-D error 3-DoF %.2f m, 6-DoF %.2f m "
      "(6-DoF / 3-DoF = %.1fx); attitude noise alone costs %.2f m\n",
      fix3, frames, fix6, frames, mean(err3), mean(err6), mean(err6) / std::max(1e-9, mean(err3)),
      agl * std::tan(common::DegToRad(att_sigma_deg)));
  return 0;
}
