// navmark locate FLIGHT --out RUN [--cache DIR] [tile query as preloaded] [--six-dof]
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "cli/commands.h"
#include "client/flight_journal.h"
#include "client/pose/keypoints.h"
#include "client/pose/onboard_locator.h"
#include "client/scale_filter.h"
#include "client/wide_area_search.h"
#include "common/camera_pose.h"
#include "common/descriptor_kind.h"
#include "common/progress.h"
#include "eval/run_folder.h"
#include "sim/flight_folder.h"

namespace navmark::cli {
namespace fs = std::filesystem;

namespace {

// The wide-area search over 3 sigma of the INS prior of `first`: cells at the zoom that bounds
// the nadir footprint (§4.2), reference landmarks from every cached tile the extent covers.
common::StatusOr<std::unique_ptr<client::WideAreaSearch>> MakeSearch(
    client::TileCache& cache, const client::pose::LocatorOptions& lo,
    const common::PinholeIntrinsics& camera, const sim::FramePose& first, int64_t k,
    client::SearchOptions options, double* agl_out) {
  const double sn = std::sqrt(std::max(1.0, first.ins_var_n_m2));
  const double se = std::sqrt(std::max(1.0, first.ins_var_e_m2));
  // The preloaded tiles over the extent.
  NAVMARK_ASSIGN_OR_RETURN(auto coarse, client::SearchGrid::Around(
                                            first.ins_lat_deg, first.ins_lon_deg, sn, se, lo.zoom));
  std::vector<v1::LandmarkColumns> tiles;
  double hsum = 0;
  int64_t hn = 0;
  for (int c = 0; c < coarse.size(); ++c) {
    auto got = cache.Get(coarse.Tile(c), lo.query);
    if (!got.ok()) continue;
    for (double h : got->response.landmarks().height_m()) hsum += h, ++hn;
    tiles.push_back(std::move(*got->response.mutable_landmarks()));
  }
  if (hn == 0) {
    return common::FailedPrecondition(
        "no cached landmarks in the search extent (3 sigma of the "
        "INS position): preload it first");
  }
  const double agl = first.ins_height_m - hsum / hn;
  *agl_out = agl;
  NAVMARK_ASSIGN_OR_RETURN(const int zoom, client::SearchZoom(camera, agl, first.ins_lat_deg));
  NAVMARK_ASSIGN_OR_RETURN(
      auto grid, client::SearchGrid::Around(first.ins_lat_deg, first.ins_lon_deg, sn, se, zoom));
  // Landmarks binned into the grid's cells.
  std::vector<v1::LandmarkColumns> cells(size_t(grid.size()));
  for (const auto& t : tiles) {
    for (int i = 0; i < t.id_size(); ++i) {
      const int c = grid.CellOf(t.lat_deg(i), t.lon_deg(i));
      if (c < 0) continue;
      auto& d = cells[size_t(c)];
      d.add_id(t.id(i));
      d.add_lat_deg(t.lat_deg(i));
      d.add_lon_deg(t.lon_deg(i));
      d.add_height_m(t.height_m(i));
      d.add_abs_scale_m(t.abs_scale_m(i));
      d.add_orientation_deg(t.orientation_deg(i));
      d.add_response(t.response(i));
      d.mutable_navrank()->push_back(t.navrank()[i]);
      d.add_sigma_h_m(t.sigma_h_m(i));
      d.add_sigma_v_m(t.sigma_v_m(i));
      d.set_descriptor_bytes(t.descriptor_bytes());
      d.mutable_descriptors()->append(t.descriptors(), size_t(i) * t.descriptor_bytes(),
                                      t.descriptor_bytes());
    }
  }
  std::vector<const v1::LandmarkColumns*> ptrs;
  for (const auto& c : cells) ptrs.push_back(&c);
  double lo_scale = 0, hi_scale = 0;
  if (lo.scale_filter) {
    NAVMARK_ASSIGN_OR_RETURN(auto w,
                             client::ResolvableLandmarkScales(camera, agl, lo.min_keypoint_px));
    lo_scale = w.min_m;
    hi_scale = w.max_m;
  }
  auto ref = client::BuildSearchReference(grid, ptrs, k, lo_scale, hi_scale);
  if (ref.size() == 0) return common::FailedPrecondition("the search's reference set is empty");
  options.nominal_gsd_m = agl / camera.fx;
  return client::WideAreaSearch::Create(grid, std::move(ref), options);
}

// North and east (m) from the aircraft to the ground under the image centre, `agl` below, for
// the prior's attitude.
Eigen::Vector2d CentreOffsetNe(const common::PinholeIntrinsics& camera,
                               const common::CameraMount& mount,
                               const client::pose::PosePrior& prior, double agl) {
  const common::CameraPose pose = common::CameraPoseFromBody(prior.body, prior.attitude, mount);
  const Eigen::Vector3d d = common::EcefToNedAt(prior.body) * pose.R_cam_ecef *
                            camera.Ray({(camera.width - 1) / 2.0, (camera.height - 1) / 2.0});
  if (d.z() <= 1e-3) return Eigen::Vector2d::Zero();  // at or above the horizon
  return d.head<2>() * (agl / d.z());
}

}  // namespace

void RegisterLocate(CLI::App& app, GlobalFlags&, Action& action) {
  static std::string flight_dir, out, cache_dir = "navmark-cache", kind = "brisk", label;
  static int zoom = 15, k = 10000, j = 5000, min_navrank = 0, frame_landmarks = 0;
  static int64_t max_frames = 0;
  static double min_scale = 0, max_scale = 0;
  static bool six_dof = false, no_scale_filter = false, quiet = false, overwrite = false;
  static bool search = false;
  static int64_t search_k = 200000;
  static int search_f = 1000, search_nprobe = 16;
  static std::string search_index = "ivf";
  static bool no_search_check = false;
  CLI::App* cmd =
      app.add_subcommand("locate", "run the onboard fine tracking over a flight folder");
  cmd->footer(
      "For every frame of a flight folder (`navmark sim`), takes the INS solution of poses.csv\n"
      "as the prior, reads the landmarks its footprint covers from the tile cache alone (no\n"
      "link needed: preload first), and fixes the position (dissertation ch. V): BRISK\n"
      "keypoints, guided matching around the INS projection, 3-DoF (INS attitude held) or\n"
      "6-DoF LO-RANSAC, Levenberg-Marquardt with landmark uncertainty. Writes a run folder\n"
      "(run.json, fixes.csv; README \"Run folders\") and the flight recorder's journal\n"
      "(flight.journal: Q_t, I_t, O_t per frame) for `navmark upload`.\n\n"
      "The tile query flags must match the preload's (the cache keys tiles by query).\n\n"
      "Examples:\n"
      "  navmark locate flights/pass --cache cache --out runs/pass-3dof\n"
      "  navmark locate flights/pass --cache cache --out runs/pass-6dof --six-dof");
  cmd->add_option("flight", flight_dir, "flight folder")->required();
  cmd->add_option("--out", out, "run folder to write")->required();
  cmd->add_option("--cache", cache_dir, "tile cache folder (as preloaded)")->capture_default_str();
  cmd->add_option("--zoom", zoom, "tile zoom of the preload")->capture_default_str();
  cmd->add_option("--kind", kind, "descriptor kind of the preload")->capture_default_str();
  cmd->add_option("-k", k, "landmarks per tile of the preload, and at most this many per frame")
      ->capture_default_str();
  cmd->add_option("--frame-landmarks", frame_landmarks,
                  "at most this many landmarks per frame (default: -k)");
  cmd->add_option("--min-scale", min_scale, "preload's absolute-scale window, m");
  cmd->add_option("--max-scale", max_scale, "preload's absolute-scale window, m (0: none)");
  cmd->add_option("--min-navrank", min_navrank, "preload's NavRank floor");
  cmd->add_option("-j", j, "image keypoints per frame, strongest first")->capture_default_str();
  cmd->add_flag("--six-dof", six_dof, "estimate the attitude too (default: 3-DoF, INS attitude)");
  cmd->add_flag("--no-scale-filter", no_scale_filter, "keep every landmark and keypoint scale");
  cmd->add_option("--frames", max_frames, "stop after this many frames");
  cmd->add_flag("--search", search,
                "wide-area search first (ch. IV): track only once its peak is confident");
  cmd->add_option("--search-k", search_k, "landmarks in the search's reference set (k)")
      ->capture_default_str();
  cmd->add_option("--search-f", search_f, "query keypoints per frame for the search (f)")
      ->capture_default_str();
  cmd->add_option("--search-index", search_index,
                  "2-NN search of the wide-area search: ivf (inverted file) or exact")
      ->check(CLI::IsMember({"ivf", "exact"}))
      ->capture_default_str();
  cmd->add_option("--search-nprobe", search_nprobe, "lists the ivf index probes per query")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_flag("--no-search-check", no_search_check,
                "hand over on the posterior alone (no geometric check of the top cells)");
  cmd->add_option("--label", label, "label of the run in reports (default: the folder's name)");
  cmd->add_flag("--overwrite", overwrite, "replace an existing run folder");
  cmd->add_flag("-q,--quiet", quiet, "no progress bar");
  cmd->callback([&] {
    action = [&] {
      auto flight = sim::ReadFlight(flight_dir);
      if (!flight.ok()) return Fail(flight.status().message());
      if (fs::exists(out) && !overwrite) {
        return Fail("'" + out + "' exists; choose another --out or pass --overwrite");
      }
      auto kd = common::ParseDescriptorKind(kind);
      if (!kd.ok()) return Fail(kd.status().message());
      if (*kd == common::DescriptorKind::kSift) {
        return Fail(
            "locate matches binary descriptors on board (brisk, orb, akaze); a sift "
            "database cannot be used: ingest with --detector brisk|orb|akaze");
      }
      auto cache = client::TileCache::Open(cache_dir, int64_t(1) << 40);
      if (!cache.ok()) return Fail(cache.status().message());
      if ((*cache)->List().empty()) {
        return Fail("the tile cache '" + cache_dir + "' is empty: run `navmark preload` first");
      }
      client::pose::LocatorOptions lo;
      lo.zoom = zoom;
      lo.query.set_kind(static_cast<v1::DescriptorKind>(*kd));
      lo.query.set_k(uint32_t(k));
      lo.query.set_min_scale_m(float(min_scale));
      lo.query.set_max_scale_m(float(max_scale));
      lo.query.set_min_navrank(uint32_t(min_navrank));
      lo.max_landmarks = frame_landmarks > 0 ? frame_landmarks : k;
      lo.max_keypoints = j;
      lo.scale_filter = !no_scale_filter;
      lo.tracker.six_dof = six_dof;
      client::pose::OnboardLocator locator(cache->get(), flight->info.camera, flight->info.mount,
                                           lo);
      std::error_code ec;
      fs::remove_all(out, ec);
      fs::create_directories(out, ec);
      if (ec) return Fail("cannot create '" + out + "': " + ec.message());
      auto journal = client::FlightJournal::Open((fs::path(out) / "flight.journal").string(),
                                                 flight->info.name);
      if (!journal.ok()) return Fail(journal.status().message());
      eval::RunOutput run;
      run.label = label.empty() ? fs::path(out).filename().string() : label;
      run.has_fixes = true;
      run.settings_json = nlohmann::json{
          {"mode", six_dof ? "6dof" : "3dof"},
          {"scale_filter", !no_scale_filter},
          {"k", k},
          {"j", j},
          {"zoom", zoom},
          {"kind", kind},
          {"flight",
           flight->info.name}}.dump();
      const int64_t n = max_frames > 0 ? std::min<int64_t>(max_frames, flight->frames.size())
                                       : int64_t(flight->frames.size());
      std::unique_ptr<common::ProgressBar> bar;
      if (!quiet) bar = std::make_unique<common::ProgressBar>("locating", n);
      int fixes = 0;
      // Wide-area search: the grid over 3 sigma of the first INS prior, the reference set from
      // the cached tiles it covers.
      std::unique_ptr<client::WideAreaSearch> was;
      double agl = 0;
      std::vector<double> posterior_sum;
      if (search && n > 0) {
        client::SearchOptions so;
        so.index =
            search_index == "exact" ? client::SearchIndex::kExact : client::SearchIndex::kIvf;
        so.nprobe = search_nprobe;
        so.check = !no_search_check;
        auto made =
            MakeSearch(**cache, lo, flight->info.camera, flight->frames[0], search_k, so, &agl);
        if (!made.ok()) return Fail(made.status().message());
        was = std::move(*made);
        posterior_sum.assign(size_t(was->filter().grid().size()), 0.0);
        run.has_search = true;
      }
      // Tracking continues from the last fix, carried forward by the INS delta.
      bool tracking = false;
      int since_fix = 1 << 20;
      common::Geodetic fix_body, ins_at_fix;
      Eigen::Matrix3d fix_cov = Eigen::Matrix3d::Zero(), carried = Eigen::Matrix3d::Zero();
      for (int64_t i = 0; i < n; ++i) {
        const sim::FramePose& p = flight->frames[i];
        const cv::Mat grey =
            cv::imread((fs::path(flight_dir) / p.image).string(), cv::IMREAD_GRAYSCALE);
        if (grey.empty()) return Fail("cannot read frame '" + p.image + "'");
        client::pose::PosePrior prior;
        prior.body = {common::DegToRad(p.ins_lat_deg), common::DegToRad(p.ins_lon_deg),
                      p.ins_height_m};
        prior.attitude = {common::DegToRad(p.ins_roll_deg), common::DegToRad(p.ins_pitch_deg),
                          common::DegToRad(p.ins_yaw_deg)};
        prior.cov_ned << p.ins_var_n_m2, p.ins_cov_ne_m2, 0, p.ins_cov_ne_m2, p.ins_var_e_m2, 0, 0,
            0, p.ins_var_d_m2;
        prior.attitude_sigma_rad = common::DegToRad(
            std::max({p.ins_sigma_roll_deg, p.ins_sigma_pitch_deg, p.ins_sigma_yaw_deg}));
        if (i > 0)
          carried.diagonal() += Eigen::Vector3d(p.ins_dvar_n_m2, p.ins_dvar_e_m2, p.ins_dvar_d_m2);
        tracking = since_fix <= 10;
        if (tracking) {
          const Eigen::Vector3d d = common::LocalNed(ins_at_fix).ToNed(prior.body);
          prior.body = common::LocalNed(fix_body).FromNed(d);
          prior.cov_ned = fix_cov + carried + Eigen::Matrix3d::Identity();
        }
        bool try_track = !was || tracking;
        // Detected once, for the search and for tracking.
        const client::pose::FrameFeatures features = client::pose::DetectFeatures(grey, *kd, j);
        if (was) {
          const sim::FramePose* q = i > 0 ? &flight->frames[i - 1] : nullptr;
          Eigen::Vector3d d = Eigen::Vector3d::Zero();
          if (q) {
            // The INS delta since the previous frame moves the posterior (§4.3.4).
            const common::LocalNed prev({common::DegToRad(q->ins_lat_deg),
                                         common::DegToRad(q->ins_lon_deg), q->ins_height_m});
            d = prev.ToNed(
                {common::DegToRad(p.ins_lat_deg), common::DegToRad(p.ins_lon_deg), p.ins_height_m});
          }
          const auto top = client::pose::StrongestKeypoints(features.keypoints,
                                                            features.descriptors, size_t(search_f));
          std::vector<float> xy;
          for (const auto& kp : top.pixel) {
            xy.push_back(float(kp.x()));
            xy.push_back(float(kp.y()));
          }
          const auto st = was->Step(top.descriptors.data(), top.size(), d.x(), d.y(),
                                    p.ins_dvar_n_m2 + 1, p.ins_dvar_e_m2 + 1, xy.data(),
                                    flight->info.camera.width, flight->info.camera.height);
          for (size_t c = 0; c < posterior_sum.size(); ++c)
            posterior_sum[c] += was->filter().posterior()[c];
          const auto b = was->filter().grid().Bounds(st.peak);
          eval::SearchRow sr;
          sr.frame = p.frame;
          sr.time_s = p.time_s;
          sr.peak_min_lat_deg = b.min_lat;
          sr.peak_max_lat_deg = b.max_lat;
          sr.peak_min_lon_deg = b.min_lon;
          sr.peak_max_lon_deg = b.max_lon;
          sr.peak_mass = st.peak_mass;
          sr.confident = st.confident;
          sr.likelihood_ms = st.likelihood_ms;
          run.search.push_back(sr);
          if (!tracking && st.confident) {
            if (st.checked_cell >= 0) {
              // Handover after the geometric check: the ground its similarity puts under the
              // image centre, shifted back to the aircraft by the INS attitude's offset of
              // that point from nadir (tens of metres) and its own uncertainty.
              const Eigen::Vector2d off =
                  CentreOffsetNe(flight->info.camera, flight->info.mount, prior, agl);
              prior.body = common::LocalNed({common::DegToRad(st.centre_lat_deg),
                                             common::DegToRad(st.centre_lon_deg), 0})
                               .FromNed({-off.x(), -off.y(), 0});
              prior.body.height = p.ins_height_m;
              const double sc = std::max(30.0, was->filter().grid().cell_m() / 20);
              prior.cov_ned = Eigen::Vector3d(sc * sc, sc * sc, p.ins_var_d_m2).asDiagonal();
            } else {
              // Handover on the posterior alone: the confident cell is the prior.
              prior.body = {common::DegToRad((b.min_lat + b.max_lat) / 2),
                            common::DegToRad((b.min_lon + b.max_lon) / 2), p.ins_height_m};
              const double sc = was->filter().grid().cell_m() / 2;
              prior.cov_ned = Eigen::Vector3d(sc * sc, sc * sc, p.ins_var_d_m2).asDiagonal();
            }
            try_track = true;
          }
        }
        if (!try_track) {
          eval::FixRow row;
          row.frame = p.frame;
          row.time_s = p.time_s;
          row.status = "refused";
          row.reason = "searching";
          row.mode = six_dof ? "6dof" : "3dof";
          run.fixes.push_back(row);
          client::FrameObservations obs;
          obs.frame = p.frame;
          obs.time_s = p.time_s;
          if (auto s2 = journal->Append(obs); !s2.ok()) return Fail(s2.message());
          ++since_fix;
          if (bar) bar->Update(i + 1, std::to_string(fixes) + " fixes");
          continue;
        }
        auto r = locator.Locate(features, prior);
        if (!r.ok()) return Fail("frame " + std::to_string(p.frame) + ": " + r.status().message());
        const auto& t = r->track;
        eval::FixRow row;
        row.frame = p.frame;
        row.time_s = p.time_s;
        row.status = t.fix ? "fix" : "refused";
        row.reason = t.fix ? "" : t.reason;
        row.mode = six_dof ? "6dof" : "3dof";
        if (t.fix) {
          since_fix = 0;
          fix_body = t.body;
          fix_cov = t.cov_ned;
          carried.setZero();
          ins_at_fix = {common::DegToRad(p.ins_lat_deg), common::DegToRad(p.ins_lon_deg),
                        p.ins_height_m};
        } else {
          ++since_fix;
        }
        if (t.fix) {
          ++fixes;
          row.lat_deg = common::RadToDeg(t.body.lat);
          row.lon_deg = common::RadToDeg(t.body.lon);
          row.height_m = t.body.height;
          row.roll_deg = common::RadToDeg(t.attitude.roll);
          row.pitch_deg = common::RadToDeg(t.attitude.pitch);
          row.yaw_deg = common::RadToDeg(t.attitude.yaw);
          row.var_n_m2 = t.cov_ned(0, 0);
          row.var_e_m2 = t.cov_ned(1, 1);
          row.var_d_m2 = t.cov_ned(2, 2);
        }
        row.inliers = t.inliers;
        row.candidates = t.candidates;
        row.extract_ms = r->extract_ms;
        row.match_ms = t.match_ms + r->load_ms;
        row.ransac_ms = t.ransac_ms;
        row.refine_ms = t.refine_ms;
        run.fixes.push_back(row);
        client::FrameObservations obs;
        obs.frame = p.frame;
        obs.time_s = p.time_s;
        obs.queried = t.queried;
        if (t.fix) {
          obs.inliers = t.inlier_ids;
          obs.outliers = t.outlier_ids;
        }
        if (auto s = journal->Append(obs); !s.ok()) return Fail(s.message());
        if (bar) bar->Update(i + 1, std::to_string(fixes) + " fixes");
      }
      if (bar) bar->Finish();
      if (was) {
        for (int c = 0; c < was->filter().grid().size(); ++c) {
          const auto b = was->filter().grid().Bounds(c);
          run.posterior.push_back({b.min_lat, b.min_lon, b.max_lat, b.max_lon, posterior_sum[c]});
        }
      }
      if (auto s = eval::WriteRun(out, run); !s.ok()) return Fail(s.message());
      std::printf("located %lld frames of %s: %d fixes (%.1f %%)\n", static_cast<long long>(n),
                  flight->info.name.c_str(), fixes, n ? 100.0 * fixes / n : 0.0);
      std::printf("  run folder %s (fixes.csv, run.json), journal %s/flight.journal\n", out.c_str(),
                  out.c_str());
      std::printf("  evaluate: navmark eval %s --run %s\n", flight_dir.c_str(), out.c_str());
      return 0;
    };
  });
}

}  // namespace navmark::cli
