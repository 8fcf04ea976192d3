// Fine tracking of one frame against template landmarks (DescriptorKind::kTemplate): the frame
// rectified onto the ground with the INS attitude and height at the templates' pixel size,
// its oriented-gradient channels correlated with the templates the prior says it sees
// (match/template_matcher.h), and the matches through the same pose stages, gates and
// recorder sets as keypoint matches (solve_fix.h); a fix that moves the attitude far from the
// INS's is matched again on the frame rectified with its own pose (TrackerOptions::
// rematch_attitude_deg). For imagery of another year or season, where keypoint descriptors
// no longer match.
#pragma once

#include <opencv2/core.hpp>
#include <optional>

#include "client/match/landmarks.h"
#include "client/match/template_channel_cache.h"
#include "client/track/track_types.h"
#include "common/camera.h"
#include "features/channel_kind.h"

namespace navmark::client::track {

struct TemplateTrackerOptions {
  int max_radius_px = 120;   // the coarse window's bound, grid pixels
  int fine_radius_px = 4;    // grid pixels around the coarse shift
  int max_templates = 160;   // matched per frame, spread evenly over the ground it sees
  double min_score = 0.25;   // normalised correlation of a kept match
  double match_sigma = 0.5;  // a match's 1-sigma error, grid pixels
  double max_off_nadir_deg = 60;
  // The floor of the image's noise re-stated at its residuals (TrackerOptions::
  // min_noise_scale, which this replaces for templates): found where they are at the frame's
  // edge too, templates within a year match at 0.09 of the stated noise, and the fixes and
  // the solution are better at a fifth of it than at half (docs/aircraft.md, "Templates at the
  // frame's edge found where they are"); at a tenth, rising with what the flight learned, the
  // same fixes and solution say what they are (within a year 66-79 % inside 1 sigma per axis
  // from 0.1 to 2 deg, against 78-93 % from a fifth). Over another year's map the residuals
  // miss what the matches share (the other year's ground), so OnboardLocator raises it with
  // what the flight learned of the map (TemplateNoiseFloor).
  double min_noise_scale = 0.1;
  // The landmarks' learned spread (what repeats of their misses, m per axis: LandmarkResiduals)
  // from which the floor is the keypoints': 3.3 m, a map sigma of 1 m at the default 0.3 per
  // spread (within a year the flight learns 0.4-0.5 m, across years 5-7 m).
  double floor_spread_m = 10.0 / 3;
  // The channels correlated: CFOG, or the double-angle orientation (features/channel_kind.h).
  features::ChannelKind channels = features::ChannelKind::kCfog;
};

// The templates' floor of the image's noise over a map whose landmarks the flight has learned
// to miss by `spread_m` (what repeats of their misses, per axis; nullopt before it has learned
// it): from t.min_noise_scale, over a map that agrees with the flight, linearly up to
// `keypoint_floor` at t.floor_spread_m and beyond; `keypoint_floor` until learned (a map is off
// until its fixes show otherwise).
double TemplateNoiseFloor(const TemplateTrackerOptions& t, double keypoint_floor,
                          std::optional<double> spread_m);

// `grey` is the 8-bit frame; `landmarks` hold 32 x 32 templates. `channels` (optional) keeps
// the templates' channels from frame to frame.
TrackResult TrackFrameByTemplates(const cv::Mat& grey, const match::Landmarks& landmarks,
                                  const common::PinholeIntrinsics& camera,
                                  const common::CameraMount& mount, const PosePrior& prior,
                                  const TrackerOptions& options = {},
                                  const TemplateTrackerOptions& template_options = {},
                                  match::TemplateChannelCache* channels = nullptr);

}  // namespace navmark::client::track
