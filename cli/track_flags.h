// The flags that say how a flight is tracked over a preloaded cache (tile query as preloaded,
// keypoints, pose mode, camera), shared by `locate` and `calibrate`, and the conversions from
// them and from a flight folder's rows to what client::Navigator takes.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include "client/navigator.h"
#include "common/camera.h"
#include "common/descriptor_kind.h"
#include "common/status.h"
#include "flight/flight_folder.h"

namespace navmark::cli {

struct TrackFlags {
  std::string cache_dir = "navmark-cache", kind = "brisk", camera_file;
  std::string template_channels = "cfog";
  int zoom = 15, k = 10000, j = 5000, min_navrank = 0, frame_landmarks = 0;
  int templates = client::track::TemplateTrackerOptions{}.max_templates;
  double min_scale = 0, max_scale = 0;
  double relief_sigma = 3;
  std::string image_noise = "residuals";
  double robust_loss = 1;
  std::string learn_residuals = "on";
  double map_sigma_per_spread = client::track::LocatorOptions{}.map_sigma_per_spread;
  double rematch_attitude = client::track::TrackerOptions{}.rematch_attitude_deg;
  bool six_dof = false, hold_attitude = false, attitude_prior = false, no_scale_filter = false;
};

void AddTrackFlags(CLI::App* cmd, TrackFlags& f);

// The kind to track with; refused for kinds that cannot be matched on board.
common::StatusOr<common::DescriptorKind> TrackKind(const TrackFlags& f);
// How the attitude is treated: free ("6dof"), estimated with the INS attitude as a prior
// ("map"), or held ("3dof").
std::string ModeOf(const TrackFlags& f);
client::NavigatorOptions NavigatorOptionsFrom(const TrackFlags& f, common::DescriptorKind kind);

// The camera the aircraft believes it flies: the flight's nominal one; `camera_file` a
// calibration (`navmark calibrate`), "truth" the simulated flight's true camera.
common::Status ChooseCamera(const flight::FlightInfo& info, const std::string& camera_file,
                            common::PinholeIntrinsics* camera, common::CameraMount* mount);

}  // namespace navmark::cli
