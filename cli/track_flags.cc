#include "cli/track_flags.h"

#include <cstdio>
#include <string>

#include "client/track/template_tracker.h"
#include "features/channel_kind.h"
#include "flight/camera_file.h"

namespace navmark::cli {

void AddTrackFlags(CLI::App* cmd, TrackFlags& f) {
  cmd->add_option("--cache", f.cache_dir, "tile cache folder (as preloaded)")
      ->capture_default_str();
  cmd->add_option("--camera", f.camera_file,
                  "camera calibration file (`navmark calibrate`) instead of the flight's nominal "
                  "camera; 'truth': the simulated flight's true camera");
  cmd->add_option("--zoom", f.zoom, "tile zoom of the preload")->capture_default_str();
  cmd->add_option("--kind", f.kind, "descriptor kind of the preload")->capture_default_str();
  cmd->add_option("-k", f.k, "landmarks per tile of the preload, and at most this many per frame")
      ->capture_default_str();
  cmd->add_option("--frame-landmarks", f.frame_landmarks,
                  "at most this many landmarks per frame (default: -k)");
  cmd->add_option("--min-scale", f.min_scale, "preload's absolute-scale window, m");
  cmd->add_option("--max-scale", f.max_scale, "preload's absolute-scale window, m (0: none)");
  cmd->add_option("--min-navrank", f.min_navrank, "preload's NavRank floor");
  cmd->add_option("-j", f.j, "image keypoints per frame, strongest first")->capture_default_str();
  auto* six = cmd->add_flag("--six-dof", f.six_dof,
                            "solve the attitude from the image alone, ignoring the INS's (P3P); "
                            "default: estimated with the INS attitude as its prior");
  cmd->add_flag("--hold-attitude", f.hold_attitude,
                "hold the INS attitude as given (3-DoF), its error folded into the fix's "
                "covariance; the default estimates it")
      ->excludes(six);
  // The default since the attitude is estimated with the INS's as its prior; kept so that
  // scripts written for it still run.
  cmd->add_flag("--attitude-prior", f.attitude_prior)->group("");
  cmd->add_option("--relief-sigma", f.relief_sigma,
                  "of a landmark's height error, the part that is its own (m): the relief a DEM or "
                  "a terrain height leaves within one frame's footprint; the rest, common to the "
                  "footprint, moves only the fix's height")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  // The templates' floor from its default, so that the help says what the code does.
  char floor[16];
  std::snprintf(floor, sizeof floor, "%g", client::track::TemplateTrackerOptions{}.min_noise_scale);
  cmd->add_option(
         "--image-noise", f.image_noise,
         std::string("residuals: each fix's noise is scaled by its residuals' sigma factor "
                     "(fixes.csv noise_scale; 0.5-10 times the stated pixel and landmark noise, "
                     "for templates from ") +
             floor +
             " over a map the flight learned to agree with it), so worse matches weigh less "
             "against the INS attitude, better ones more, and the covariance says so; stated: "
             "the stated noise as it is")
      ->check(CLI::IsMember({"residuals", "stated"}))
      ->capture_default_str();
  cmd->add_option("--robust-loss", f.robust_loss,
                  "the pose refinement's Cauchy loss scale, in sigmas of a match's noise: a match "
                  "farther off weighs less (0: least squares)")
      ->check(CLI::Range(0.0, 100.0))
      ->capture_default_str();
  cmd->add_option("--learn-residuals", f.learn_residuals,
                  "on: each landmark moved by where the flight's earlier fixes saw it (its mean "
                  "residual, shrunk by how much of it the sightings' scatter explains; the "
                  "frame's mean move left to the pose): another year's imagery's differences "
                  "repeat from frame to frame; off: the landmarks where the map has them")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  cmd->add_option("--map-sigma-per-spread", f.map_sigma_per_spread,
                  "with --learn-residuals on: the fixes' map sigma (the offset the landmarks "
                  "under the footprint share) is this many times the spread of what repeats in "
                  "their residuals, once the flight has learned it (--map-sigma until then), and "
                  "the navigation solution's sigma takes it as the map's shared offset; 0: "
                  "--map-sigma throughout")
      ->check(CLI::Range(0.0, 10.0))
      ->capture_default_str();
  cmd->add_option("--rematch-attitude", f.rematch_attitude,
                  "a fix whose attitude is more than this far from the INS's (deg) is matched "
                  "again where it puts the landmarks, inside its own uncertainty, and solved "
                  "against the same INS prior (fixes.csv passes 2); 0: every frame matched once")
      ->check(CLI::Range(0.0, 90.0))
      ->capture_default_str();
  cmd->add_flag("--no-scale-filter", f.no_scale_filter, "keep every landmark and keypoint scale");
  cmd->add_option("--template-channels", f.template_channels,
                  "with --kind template, the channels correlated: cfog (oriented gradients, Ye et "
                  "al. 2019; its authors state terms of use, see docs/operator.md) or orientation "
                  "(the double-angle gradient orientation)")
      ->check(CLI::IsMember({"cfog", "orientation"}))
      ->capture_default_str();
  cmd->add_option("--templates", f.templates,
                  "with --kind template, at most this many templates matched per frame, spread "
                  "evenly over the ground it sees")
      ->check(CLI::Range(8, 4000))
      ->capture_default_str();
}

common::StatusOr<common::DescriptorKind> TrackKind(const TrackFlags& f) {
  NAVMARK_ASSIGN_OR_RETURN(auto kind, common::ParseDescriptorKind(f.kind));
  if (kind == common::DescriptorKind::kSift) {
    return common::InvalidArgument(
        "tracking matches binary descriptors (brisk, orb, akaze) or templates on board; a sift "
        "database cannot be used: ingest with --detector brisk|orb|akaze|template");
  }
  return kind;
}

std::string ModeOf(const TrackFlags& f) {
  return f.six_dof ? "6dof" : f.hold_attitude ? "3dof" : "estimate";
}

client::NavigatorOptions NavigatorOptionsFrom(const TrackFlags& f, common::DescriptorKind kind) {
  client::NavigatorOptions o;
  o.kind = kind;
  client::track::LocatorOptions& lo = o.locator;
  lo.zoom = f.zoom;
  lo.query.set_kind(static_cast<v1::DescriptorKind>(kind));
  lo.query.set_k(uint32_t(f.k));
  lo.query.set_min_scale_m(float(f.min_scale));
  lo.query.set_max_scale_m(float(f.max_scale));
  lo.query.set_min_navrank(uint32_t(f.min_navrank));
  lo.max_landmarks = f.frame_landmarks > 0 ? f.frame_landmarks : f.k;
  lo.max_keypoints = f.j;
  lo.scale_filter = !f.no_scale_filter;
  lo.tracker.attitude = f.six_dof         ? client::track::AttitudeMode::kFree
                        : f.hold_attitude ? client::track::AttitudeMode::kHold
                                          : client::track::AttitudeMode::kEstimate;
  lo.tracker.landmark_relief_sigma_m = f.relief_sigma;
  lo.tracker.scale_noise_by_residuals = f.image_noise == "residuals";
  lo.tracker.cauchy_scale = f.robust_loss;
  // The flag's check admits only names that parse.
  const auto channels = features::ParseChannelKind(f.template_channels);
  lo.templates.channels = channels.ok() ? *channels : features::ChannelKind::kCfog;
  o.template_search.channels = lo.templates.channels;
  lo.templates.max_templates = f.templates;
  lo.learn_residuals = f.learn_residuals == "on";
  lo.map_sigma_per_spread = f.map_sigma_per_spread;
  lo.tracker.rematch_attitude_deg = f.rematch_attitude;
  return o;
}

common::Status ChooseCamera(const flight::FlightInfo& info, const std::string& camera_file,
                            common::PinholeIntrinsics* camera, common::CameraMount* mount) {
  *camera = info.nominal_camera;
  *mount = info.nominal_mount;
  if (camera_file.empty() || camera_file == "nominal") return common::OkStatus();
  if (camera_file == "truth") {
    // Simulation only: the camera that rendered the frames, the best a calibration can do.
    *camera = info.camera;
    *mount = info.mount;
    return common::OkStatus();
  }
  NAVMARK_ASSIGN_OR_RETURN(auto file, flight::ReadCameraFile(camera_file));
  if (file.camera.width != camera->width || file.camera.height != camera->height) {
    return common::InvalidArgument(
        "the camera file '" + camera_file + "' is for " + std::to_string(file.camera.width) + "x" +
        std::to_string(file.camera.height) + " px images, the flight's frames are " +
        std::to_string(camera->width) + "x" + std::to_string(camera->height) +
        ": calibrate this camera");
  }
  *camera = file.camera;
  *mount = file.mount;
  return common::OkStatus();
}

}  // namespace navmark::cli
