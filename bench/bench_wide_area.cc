// The dissertation's Tables 2, 3 and 4 (§4.4) reproduced: wide-area search over a large world
// with INS drift, for k reference landmarks x j query keypoints per frame:
//   Table 2  correct-detection rate (the posterior's peak is the true cell), all frames and
//            after the first correct handover;
//   Table 3  likelihood time per frame (2-NN search + binning, median, ms);
//   Table 4  time to first fix: flight time until the first correct confident handover (s).
// Plus wrong handovers and the index's build time and memory. The reference landmarks are
// BRISK over the world image exactly as ingest makes them (grey, the same detector),
// georeferenced pixel centres, binned into the search grid's cells by response (j = k / n
// per cell); the store and the cache are not in the loop (the end-to-end path is
// `navmark locate --search`, tested in tests/e2e and measured by scripts/search_experiment.sh).
//
//   scripts/wide_area_tables.sh     # makes the world and the flights, then runs this
#include <gdal_priv.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <map>
#include <opencv2/imgcodecs.hpp>

#include "bench_features.h"
#include "bench_support.h"
#include "client/match/scale_filter.h"
#include "client/search/search_grid.h"
#include "client/search/wide_area_search.h"
#include "common/camera_footprint.h"
#include "common/geodesy.h"
#include "common/stopwatch.h"
#include "flight/flight_folder.h"
#include "geodata/image_source.h"
#include "geodata/raster_georef.h"

using namespace navmark;

namespace {

struct Landmarks {
  std::vector<double> lat, lon;
  std::vector<float> scale_m, response;
  cv::Mat desc;
};

struct Frame {
  cv::Mat desc;           // strongest first
  std::vector<float> xy;  // pixel positions, interleaved
};

struct Cell {  // one (k, j) setting
  std::vector<double> ttff_s;
  int frames = 0, detected = 0, after = 0, after_detected = 0, wrong_handovers = 0;
  int flights_without_fix = 0;
  std::vector<double> likelihood_ms;
};

// BRISK over the whole world image, georeferenced pixel centres: the reference landmarks.
Landmarks WorldLandmarks(const std::string& world, int threshold) {
  GDALAllRegister();
  GDALDataset* ds = static_cast<GDALDataset*>(GDALOpen(world.c_str(), GA_ReadOnly));
  if (!ds) bench::Check(common::NotFound("cannot open " + world), "open the world");
  auto src = geodata::ImageSource::Open(*ds, 0, world);
  bench::Check(src.status(), "open " + world);
  auto georef = geodata::RasterGeoreference::FromDataset(*ds, world);
  bench::Check(georef.status(), "georeference " + world);
  double gt[6];
  ds->GetGeoTransform(gt);
  const double world_gsd = std::abs(gt[1]);
  cv::Mat grey, mask;
  bench::Check(src->Read({0, 0, ds->GetRasterXSize(), ds->GetRasterYSize()}, &grey, &mask), "read");
  GDALClose(ds);
  const common::Stopwatch t0;
  bench::Features wf = bench::DetectTiled(grey, SIZE_MAX, threshold);
  Landmarks lm;
  std::vector<double> x, y;
  for (const auto& k : wf.kp) {
    x.push_back(k.pt.x + 0.5);
    y.push_back(k.pt.y + 0.5);
    lm.scale_m.push_back(float(k.size * world_gsd));
    lm.response.push_back(k.response);
  }
  bench::Check(georef->PixelToLonLat(x, y), "georeference the landmarks");
  lm.lon = std::move(x);
  lm.lat = std::move(y);
  lm.desc = wf.desc;
  std::printf("%s\nworld: %s, %dx%d px at %.1f m; %zu BRISK landmarks (threshold %d) in %.1f s\n",
              bench::MachineLine().c_str(), world.c_str(), grey.cols, grey.rows, world_gsd,
              lm.lat.size(), threshold, t0.Ms() / 1000);
  return lm;
}

// The landmarks binned into the grid's cells, as the cache would hold them.
std::vector<v1::LandmarkColumns> BinIntoCells(const Landmarks& lm,
                                              const client::search::SearchGrid& grid) {
  std::vector<v1::LandmarkColumns> tiles(size_t(grid.size()));
  for (size_t i = 0; i < lm.lat.size(); ++i) {
    const int c = grid.CellOf(lm.lat[i], lm.lon[i]);
    if (c < 0) continue;
    auto& t = tiles[size_t(c)];
    t.add_id(int64_t(i));
    t.add_lat_deg(lm.lat[i]);
    t.add_lon_deg(lm.lon[i]);
    t.add_abs_scale_m(lm.scale_m[i]);
    t.add_response(lm.response[i]);
    t.mutable_navrank()->push_back(0);
    t.set_descriptor_bytes(uint32_t(lm.desc.cols));
    t.mutable_descriptors()->append(lm.desc.ptr<char>(int(i)), size_t(lm.desc.cols));
  }
  return tiles;
}

// Each frame's keypoints once, strongest first; every j takes a prefix.
std::vector<Frame> FlightFrames(const flight::Flight& flight, const std::string& dir, int jmax,
                                int threshold) {
  std::vector<Frame> frames;
  for (const auto& p : flight.frames) {
    const cv::Mat img =
        cv::imread((std::filesystem::path(dir) / p.image).string(), cv::IMREAD_GRAYSCALE);
    if (img.empty()) bench::Check(common::NotFound(p.image), "read frame");
    bench::Features ff = bench::DetectTiled(img, size_t(jmax), threshold);
    Frame fr;
    fr.desc = ff.desc;
    for (const auto& k : ff.kp) {
      fr.xy.push_back(k.pt.x);
      fr.xy.push_back(k.pt.y);
    }
    frames.push_back(std::move(fr));
  }
  return frames;
}

// One pass of the search over a flight with j query keypoints per frame, into `cell`.
void Fly(client::search::WideAreaSearch& search, const flight::Flight& flight,
         const std::vector<Frame>& frames, const client::search::SearchGrid& grid, int64_t k, int j,
         Cell* cell, FILE* csv) {
  search.Reset();
  const auto& f0 = flight.frames.front();
  const auto& cam = flight.info.camera;
  bool fixed = false;
  for (size_t i = 0; i < frames.size(); ++i) {
    const auto& p = flight.frames[i];
    Eigen::Vector3d d = Eigen::Vector3d::Zero();
    if (i > 0) {
      const auto& q = flight.frames[i - 1];
      d = common::LocalNed(
              {common::DegToRad(q.ins.lat_deg), common::DegToRad(q.ins.lon_deg), q.ins.height_m})
              .ToNed({common::DegToRad(p.ins.lat_deg), common::DegToRad(p.ins.lon_deg),
                      p.ins.height_m});
    }
    const int n = std::min(j, frames[i].desc.rows);
    const auto s = search.Step(frames[i].desc.data, size_t(n), d.x(), d.y(), p.ins.dvar_n_m2 + 1,
                               p.ins.dvar_e_m2 + 1, frames[i].xy.data(), cam.width, cam.height);
    const int truth = grid.CellOf(p.lat_deg, p.lon_deg);
    if (csv) {
      std::fprintf(csv, "%s,%lld,%d,%lld,%d,%d,%.4f,%d,%d,%d\n", flight.info.name.c_str(),
                   (long long)k, j, (long long)p.frame, truth, s.peak, s.peak_mass,
                   int(s.confident), s.handover_cell, s.check_inliers);
    }
    ++cell->frames;
    cell->detected += s.peak == truth;
    cell->likelihood_ms.push_back(s.likelihood_ms);
    if (fixed) {
      ++cell->after;
      cell->after_detected += s.peak == truth;
    }
    if (s.confident && !fixed) {
      if (s.handover_cell == truth) {
        fixed = true;
        cell->ttff_s.push_back(p.time_s - f0.time_s);
      } else {
        ++cell->wrong_handovers;
      }
    }
  }
  if (!fixed) ++cell->flights_without_fix;
}

struct Settings {
  std::vector<int64_t> ks;
  std::vector<int> js;
  int query_threshold = 6, nprobe = 16;
  std::string index = "ivf";
  bool no_check = false;
};

// Results per (k, j), and per k the reference set held, index build time and memory.
struct Results {
  std::map<std::pair<int64_t, int>, Cell> cells;
  std::map<int64_t, std::vector<double>> build_ms, memory_mb, actual_k;
};

// Every k x j over one flight.
void RunFlight(const std::string& dir, const Landmarks& lm, const Settings& st, Results* r,
               FILE* csv) {
  auto flight = flight::ReadFlight(dir);
  bench::Check(flight.status(), "read " + dir);
  const auto& f0 = flight->frames.front();
  const auto& cam = flight->info.camera;
  const double agl = f0.agl_m;
  auto zoom = client::search::SearchZoom(cam, agl, f0.ins.lat_deg);
  bench::Check(zoom.status(), "zoom");
  auto grid =
      client::search::SearchGrid::Around(f0.ins.lat_deg, f0.ins.lon_deg, std::sqrt(f0.ins.var_n_m2),
                                         std::sqrt(f0.ins.var_e_m2), *zoom);
  bench::Check(grid.status(), "grid");
  auto window = client::match::ResolvableLandmarkScales(cam, agl, 12);
  bench::Check(window.status(), "scale window");
  const std::vector<v1::LandmarkColumns> tiles = BinIntoCells(lm, *grid);
  std::vector<const v1::LandmarkColumns*> ptrs;
  for (const auto& t : tiles) ptrs.push_back(&t);
  const int jmax = *std::max_element(st.js.begin(), st.js.end());
  const std::vector<Frame> frames = FlightFrames(*flight, dir, jmax, st.query_threshold);
  std::printf(
      "flight %s: %zu frames at %.2g Hz, grid %dx%d cells at zoom %d (%.1f km), INS "
      "sigma %.0f m, keypoints per frame %d (median)\n",
      flight->info.name.c_str(), frames.size(), flight->info.frame_rate_hz, grid->cols(),
      grid->rows(), grid->zoom(), grid->cell_m() / 1000, std::sqrt(f0.ins.var_n_m2),
      frames[frames.size() / 2].desc.rows);
  std::fflush(stdout);
  for (int64_t k : st.ks) {
    auto ref = client::search::BuildSearchReference(*grid, ptrs, k, window->min_m, window->max_m);
    r->actual_k[k].push_back(double(ref.size()));
    client::search::SearchOptions o;
    o.index =
        st.index == "ivf" ? client::search::SearchIndex::kIvf : client::search::SearchIndex::kExact;
    o.nprobe = st.nprobe;
    o.check = !st.no_check;
    auto gsd = common::NadirGsd(cam, agl);
    bench::Check(gsd.status(), "GSD");
    o.nominal_gsd_m = *gsd;
    auto search = client::search::WideAreaSearch::Create(*grid, std::move(ref), o);
    bench::Check(search.status(), "search");
    r->build_ms[k].push_back((*search)->index_build_ms());
    r->memory_mb[k].push_back(double((*search)->index_memory_bytes()) / 1e6);
    for (int j : st.js) Fly(**search, *flight, frames, *grid, k, j, &r->cells[{k, j}], csv);
  }
}

std::string Percent(double a, double b) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f %%", b > 0 ? 100 * a / b : 0.0);
  return buf;
}

std::string Number(const char* fmt, double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, fmt, v);
  return buf;
}

// Tables 2-4 and the wrong handovers, j down and k across; then the index figures.
void PrintTables(const Settings& st, Results& r) {
  auto table = [&](const char* title, auto&& value) {
    std::printf("\n%s\n| j \\ k |", title);
    for (int64_t k : st.ks) std::printf(" %8lldK |", (long long)(k / 1000));
    std::printf("\n|-------|");
    for (size_t i = 0; i < st.ks.size(); ++i) std::printf("-----------|");
    std::printf("\n");
    for (int j : st.js) {
      std::printf("| %5d |", j);
      for (int64_t k : st.ks) std::printf(" %9s |", value(r.cells[{k, j}]).c_str());
      std::printf("\n");
    }
  };
  table("Table 2: correct detection, all frames",
        [&](const Cell& c) { return Percent(c.detected, c.frames); });
  table("Table 2b: correct detection after the first correct handover",
        [&](const Cell& c) { return Percent(c.after_detected, c.after); });
  table("Table 3: likelihood time per frame, median ms (2 cores)",
        [&](const Cell& c) { return Number("%.1f", bench::Median(c.likelihood_ms)); });
  table("Table 4: time to first fix, median s of flight (flights without one: +)",
        [&](const Cell& c) {
          std::string s = c.ttff_s.empty() ? "never" : Number("%.0f", bench::Median(c.ttff_s));
          if (c.flights_without_fix) s += " +" + std::to_string(c.flights_without_fix);
          return s;
        });
  table("Wrong handovers (confident at a wrong cell before the first correct one)",
        [&](const Cell& c) { return std::to_string(c.wrong_handovers); });
  std::printf(
      "\nreference set per flight (k asked -> held after the scale window), index "
      "build and memory:\n");
  for (int64_t k : st.ks) {
    std::printf("  k %7lld: held %.0f, build %.0f ms, %.0f MB (median over flights)\n",
                (long long)k, bench::Median(r.actual_k[k]), bench::Median(r.build_ms[k]),
                bench::Median(r.memory_mb[k]));
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"wide-area search: the dissertation's Tables 2-4 over a large world"};
  std::string world;
  std::vector<std::string> flights;
  Settings st;
  st.ks = {125000, 250000, 500000, 1000000};
  st.js = {1000, 5000, 10000, 20000};
  int world_threshold = 6;
  std::string frames_csv;
  app.add_option("--world", world, "the world orthoimage (navmark world)")->required();
  app.add_option("--flight", flights, "flight folders over it (navmark sim)")->required();
  app.add_option("--k", st.ks, "reference set sizes");
  app.add_option("--j", st.js, "query keypoints per frame");
  app.add_option("--world-threshold", world_threshold, "BRISK threshold for the landmarks");
  app.add_option("--query-threshold", st.query_threshold, "BRISK threshold for the frames");
  app.add_option("--index", st.index, "ivf or exact")->check(CLI::IsMember({"ivf", "exact"}));
  app.add_option("--nprobe", st.nprobe, "lists probed per query (ivf)");
  app.add_flag("--no-check", st.no_check, "posterior-only handover (the seed's rule)");
  app.add_option("--frames-csv", frames_csv, "write every frame's result here (diagnosis)");
  CLI11_PARSE(app, argc, argv);
  FILE* csv = frames_csv.empty() ? nullptr : std::fopen(frames_csv.c_str(), "w");
  if (csv)
    std::fprintf(csv, "flight,k,j,frame,truth_cell,peak,peak_mass,confident,handover,inliers\n");
  const Landmarks lm = WorldLandmarks(world, world_threshold);
  std::printf("search: %s%s, %s handover\n",
              st.index == "ivf" ? "NavMark binary IVF, nprobe " : "exact 2-NN",
              st.index == "ivf" ? std::to_string(st.nprobe).c_str() : "",
              st.no_check ? "posterior-only" : "geometric-check");
  Results r;
  for (const std::string& dir : flights) RunFlight(dir, lm, st, &r, csv);
  PrintTables(st, r);
  if (csv) std::fclose(csv);
  return 0;
}
