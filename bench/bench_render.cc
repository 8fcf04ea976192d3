// Rendering speed of the flight simulator for 1024 x 1024 frames (goal: >= 10 frames/s on
// this machine's cores), over a real orthoimage when given one, else a generated texture.
// Baseline in the same run: the exact renderer, casting every pixel's ray (grid step 1), which
// is what the adaptive grid must agree with; the figure reported is the median frame time of
// each and their ratio, plus the largest difference between the two images.

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "bench_support.h"
#include "bench_texture.h"
#include "common/camera_footprint.h"
#include "common/camera_pose.h"
#include "common/stopwatch.h"
#include "sim/renderer.h"

using namespace navmark;

namespace {

struct Scene {
  std::unique_ptr<sim::Orthoimage> ortho;
  std::unique_ptr<sim::Terrain> terrain;
};

// The orthoimage (or a generated texture) and the terrain (a DEM, or a plane).
Scene LoadScene(std::string ortho_path, const std::string& dem_path, double terrain_msl,
                const bench::TempFolder& tmp) {
  if (ortho_path.empty()) {
    ortho_path = tmp.path() + "/texture.tif";
    if (!bench::WriteUtmGeoTiff(ortho_path, bench::NoiseTexture(4000, 4000, 42), 1.0)) {
      bench::Check(common::Internal("could not write the generated texture"), "texture");
    }
  }
  Scene sc;
  auto ortho = sim::Orthoimage::Open(ortho_path);
  bench::Check(ortho.status(), "orthoimage");
  sc.ortho = std::move(*ortho);
  auto geoid = sim::LoadGeoid();
  bench::Check(geoid.status(), "geoid");
  if (dem_path.empty()) {
    sc.terrain = std::make_unique<sim::PlaneTerrain>(terrain_msl, *geoid);
  } else {
    auto t = sim::GridTerrain::FromDem(dem_path, *geoid);
    bench::Check(t.status(), "DEM");
    sc.terrain = std::move(*t);
  }
  return sc;
}

// Render times of `n` frames along the pass (optionally keeping the frames).
std::vector<double> TimeRender(const sim::Renderer& r, int n,
                               const std::function<common::CameraPose(int)>& pose_at,
                               std::vector<cv::Mat>* keep) {
  std::vector<double> ms;
  for (int i = 0; i < n; ++i) {
    const common::Stopwatch t0;
    cv::Mat img = r.Render(pose_at(i));
    ms.push_back(t0.Ms());
    if (keep) keep->push_back(img);
  }
  return ms;
}

// Grey-level difference between the adaptive and the exact frames (valid pixels only).
std::pair<double, double> MeanAndMaxDifference(const std::vector<cv::Mat>& fast,
                                               const std::vector<cv::Mat>& exact) {
  double max_diff = 0, mean_diff = 0;
  const size_t n = exact.size();
  for (size_t i = 0; i < n; ++i) {
    cv::Mat a = fast[i], b = exact[i], d;
    cv::Mat valid = (a == a) & (b == b);
    cv::absdiff(a, b, d);
    double mx;
    cv::minMaxLoc(d, nullptr, &mx, nullptr, nullptr, valid);
    max_diff = std::max(max_diff, mx);
    mean_diff += cv::mean(d, valid)[0] / double(n);
  }
  return {mean_diff, max_diff};
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Renders 1024x1024 frames along a short pass and reports frames per second."};
  std::string ortho_path, dem_path;
  int frames = 40, size = 1024, threads = 0;
  double agl = 1500, tilt_deg = 0, terrain_msl = 480;
  app.add_option("--ortho", ortho_path, "orthoimage to render (default: a generated texture)");
  app.add_option("--dem", dem_path, "DEM (default: a plane at --terrain-height)");
  app.add_option("--terrain-height", terrain_msl, "plane height above MSL (m)");
  app.add_option("--frames", frames, "frames to time");
  app.add_option("--size", size, "frame width and height (px)");
  app.add_option("--agl", agl, "height above the terrain (m)");
  app.add_option("--tilt", tilt_deg, "camera tilt forward from nadir (deg)");
  app.add_option("--threads", threads, "OpenCV threads (0 = all cores)");
  CLI11_PARSE(app, argc, argv);
  if (threads > 0) cv::setNumThreads(threads);

  bench::TempFolder tmp;
  const Scene sc = LoadScene(ortho_path, dem_path, terrain_msl, tmp);
  const auto& o = *sc.ortho;
  // Camera: footprint about 60 % of the image's shorter side at nadir.
  const double ground = 0.6 * std::min(o.width(), o.height()) * o.gsd_m();
  const auto k = common::PinholeIntrinsics::Centred(size, size, size * agl / ground);
  auto centre = o.LatLonOf(o.width() / 2.0, o.height() / 2.0);
  const double h0 = sc.terrain->HeightAt(centre->x(), centre->y()) + agl;
  const common::LocalNed ned({common::DegToRad(centre->x()), common::DegToRad(centre->y()), h0});
  auto pose_at = [&](int i) {
    const double t = frames > 1 ? double(i) / (frames - 1) - 0.5 : 0;
    auto p = ned.FromNed({t * 0.2 * ground, 0.1 * t * ground, 0});
    p.height = h0;
    return common::CameraPoseFromBody(
        p, {common::DegToRad(2 * std::sin(i)), common::DegToRad(1), common::DegToRad(10 + i)},
        common::CameraMount::Downward(common::DegToRad(tilt_deg)));
  };
  std::printf(
      "render benchmark: %dx%d frames, %d threads, orthoimage %dx%d at %.2f m (%s),\n"
      "terrain %s, camera GSD %.2f m at nadir\n",
      size, size, cv::getNumThreads(), o.width(), o.height(), o.gsd_m(),
      ortho_path.empty() ? "generated texture" : ortho_path.c_str(), sc.terrain->Describe().c_str(),
      *common::NadirGsd(k, agl));
  sim::Renderer fast(o, *sc.terrain, k);
  sim::RenderOptions exact_opt;
  exact_opt.grid_step = 2;
  exact_opt.tolerance_px = -1;  // never accept interpolation: every pixel exact
  sim::Renderer exact(o, *sc.terrain, k, exact_opt);
  TimeRender(fast, 2, pose_at, nullptr);  // warm up
  std::vector<cv::Mat> fast_imgs, exact_imgs;
  const auto fast_ms = TimeRender(fast, frames, pose_at, &fast_imgs);
  const int n_exact = std::max(3, frames / 10);
  const auto exact_ms = TimeRender(exact, n_exact, pose_at, &exact_imgs);
  const auto [mean_diff, max_diff] = MeanAndMaxDifference(fast_imgs, exact_imgs);
  const double f50 = bench::Percentile(fast_ms, 50), e50 = bench::Percentile(exact_ms, 50);
  std::printf("\n%-34s %10s %10s %10s\n", "renderer", "p50 ms", "p90 ms", "frames/s");
  std::printf("%-34s %10.1f %10.1f %10.1f\n", "adaptive grid (default)", f50,
              bench::Percentile(fast_ms, 90), 1000 / f50);
  std::printf("%-34s %10.1f %10.1f %10.2f\n", "every ray exact (baseline)", e50,
              bench::Percentile(exact_ms, 90), 1000 / e50);
  std::printf("\nspeed-up %.1fx; grey-level difference to exact: mean %.3f, max %.2f (of 255)\n",
              e50 / f50, mean_diff, max_diff);
  std::printf("goal >= 10 frames/s: %s\n", 1000 / f50 >= 10 ? "met" : "MISSED");
  return 0;
}
