// One flight on board (dissertation ch. IV-V): fed one camera frame and the INS solution at
// that frame at a time, it runs the wide-area search until its peak is confident, hands over
// to fine tracking from the tile cache, fuses each fix with the INS (client/fusion/) and tracks
// from that solution while it holds, and records every frame in the flight recorder (eq.
// 75-79). Everything the
// aircraft does to navigate lives here; `navmark locate` adds only flags, folders and reports.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "client/cache/tile_cache.h"
#include "client/camera_check.h"
#include "client/fusion/multiple_model_filter.h"
#include "client/recorder/flight_journal.h"
#include "client/search/template_search.h"
#include "client/search/wide_area_search.h"
#include "client/track/onboard_locator.h"
#include "common/camera.h"
#include "common/descriptor_kind.h"
#include "common/ins_sample.h"
#include "common/status.h"

namespace navmark::client {

// The INS solution at a frame (common/ins_sample.h), as the navigator takes it.
using InsSample = common::InsSample;

struct NavigatorOptions {
  track::LocatorOptions locator;  // tiles as preloaded, k, j, the tracker
  common::DescriptorKind kind = common::DescriptorKind::kBrisk;  // the database's detector
  // Wide-area search first (ch. IV); without it tracking starts from the INS prior.
  bool search = false;
  search::SearchOptions search_options;           // over keypoints
  search::TemplateSearchOptions template_search;  // over templates (kind template)
  // Templates: the fine check runs at the peak once it holds this much of the posterior, and
  // two consecutive checks that agree hand over.
  double template_check_mass = 0.05;
  int64_t search_k = 200000;  // landmarks in the search's reference set
  int search_f = 1000;        // query keypoints per frame
  // Tracking holds for this many frames after the last fix used, while the navigation
  // solution's horizontal sigma stays within max_track_sigma_m (beyond it tracking's window
  // would be wider than it can search: the search takes over).
  int track_frames_after_fix = 10;
  double max_track_sigma_m = 300;
  // The navigation solution: the INS's error spec, the fixes' gate.
  fusion::FusionOptions fusion;
};

// The navigation solution after a frame (client/fusion/multiple_model_filter.h).
struct NavOutcome {
  bool valid = false;  // the filter has an INS sample
  common::Geodetic position;
  Eigen::Matrix3d cov_ned = Eigen::Matrix3d::Zero();         // m^2, NED
  Eigen::Vector2d velocity_error = Eigen::Vector2d::Zero();  // the INS's, m/s north, east
  Eigen::Vector2d velocity_sigma = Eigen::Vector2d::Zero();
  // The INS attitude error (rad, roll, pitch, yaw: the INS's minus the truth) and its sigma.
  Eigen::Vector3d attitude_error = Eigen::Vector3d::Zero();
  Eigen::Vector3d attitude_sigma = Eigen::Vector3d::Zero();
  // The map's error under the footprint (m, north and east: the fixes' minus the truth), its
  // sigma, and the probability that the map is off rather than good.
  Eigen::Vector2d map_error = Eigen::Vector2d::Zero();
  Eigen::Vector2d map_sigma = Eigen::Vector2d::Zero();
  double map_off_probability = 0;
  // This frame's fix: "used", "refused" (with the reason and its Mahalanobis d^2), "reset" (the
  // search's handover restarted a solution that refused it), or "" (none).
  std::string fix, fix_reason;
  double fix_d2 = 0;
  std::string ins_note;  // the INS sample was refused: why (the solution coasted)
};

// What one frame did.
struct FrameOutcome {
  bool searched = false;  // the wide-area search ran
  search::SearchStep search;
  bool handover = false;       // the search's confident peak started fine tracking here
  bool tracked = false;        // fine tracking ran (else still searching)
  track::LocateResult locate;  // when tracked
  NavOutcome nav;              // the fused solution after this frame
  // What the search did this frame: searching, candidate (a check passed, awaiting its
  // confirmation), handover, tracking, lost (tracking lost its lock: the search restarts from
  // the last fix carried by the INS).
  std::string event;
  // The lost lock's restart lay beyond the search's extent: the search was built again around
  // the navigation solution (its grid changed).
  bool search_rebuilt = false;
  bool fix() const { return tracked && locate.track.fix; }
  // Why there is no fix ("" with one).
  std::string reason() const {
    if (tracked) return locate.track.reason;
    return event == "candidate" ? "search: candidate awaiting confirmation" : "searching";
  }
};

class Navigator {
 public:
  // Opens the flight recorder at `journal_path` (for flight `flight_name`) and, with the
  // search, builds it over 3 sigma of `first`, the INS solution at the first frame, from the
  // tiles cached there. FAILED_PRECONDITION when the cache holds nothing there.
  static common::StatusOr<std::unique_ptr<Navigator>> Start(
      cache::TileCache* cache, const common::PinholeIntrinsics& camera,
      const common::CameraMount& mount, NavigatorOptions options, const InsSample& first,
      const std::string& journal_path, const std::string& flight_name);

  // One frame (8-bit grey) and the INS solution at it; recorded in the journal before it
  // returns. Errors: the frame cannot be described, the cache or the journal cannot be read
  // or written.
  common::StatusOr<FrameOutcome> Step(int64_t frame, double time_s, const cv::Mat& grey,
                                      const InsSample& ins);

  // The search over keypoints, over templates (null without it).
  const search::WideAreaSearch* search() const { return search_.get(); }
  const search::TemplateSearch* template_search() const { return template_search_.get(); }
  // The search's histogram filter, whichever search runs (null without one).
  const search::HistogramFilter* search_filter() const {
    return search_ ? &search_->filter()
                   : (template_search_ ? &template_search_->filter() : nullptr);
  }
  // Cache entries that failed their checksum this flight (cache/cached_landmarks.h).
  std::vector<common::TileId> damaged_tiles() const;
  // The map sigma the fixes carry as the flight learned it (track::OnboardLocator), once it has.
  std::optional<double> learned_map_sigma() const { return locator_.learned_map_sigma(); }
  // Whether the fixes so far say the camera looks miscalibrated (camera_check.h): "" if not.
  std::string camera_finding() const { return camera_check_.Finding(); }

 private:
  Navigator(cache::TileCache* cache, const common::PinholeIntrinsics& camera,
            const common::CameraMount& mount, NavigatorOptions options,
            recorder::FlightJournal journal);
  track::PosePrior PriorFromIns(const InsSample& ins) const;
  void SearchStep(const features::FrameFeatures& features, const InsSample& ins, FrameOutcome* out);
  // The search posterior's motion since the previous frame (north, east, down metres).
  Eigen::Vector3d SearchDelta(const InsSample& ins, const track::PosePrior& prior,
                              double agl_m) const;
  void HandOver(const search::SearchStep& step, const InsSample& ins,
                track::PosePrior* prior) const;
  void RecordTrack(const track::LocateResult& r, bool handover, const track::PosePrior& prior,
                   double terrain_m, NavOutcome* nav);
  // The terrain height under a located frame (the landmarks'), for the fix's geometry.
  double TerrainUnder(const track::LocateResult& r) const;
  void FillNav(NavOutcome* nav) const;
  // The image's own attitude minus this frame's INS attitude (rad; a fix with an image
  // measurement).
  Eigen::Vector3d ImageAttitudeMinusIns(const track::TrackResult& t) const;
  // What a fix says of the camera's calibration.
  CameraEvidence Evidence(const track::LocateResult& r, const InsSample& ins) const;
  // While tracking over the template search: the fix into its posterior, and whether the peak
  // is the fix's cell.
  void FollowTrack(const track::PosePrior& prior, FrameOutcome* out);
  common::Status TemplateSearchStep(const features::FrameFeatures& features, const InsSample& ins,
                                    bool tracking, const track::PosePrior& prior,
                                    FrameOutcome* out);
  // TemplateSearchStep's parts: while not tracking, the search restarted where tracking was
  // lost (or built again when flown out of its extent); the geometric check of its candidate
  // (fine template tracking at the peak's shift), confirmed over two frames for a handover.
  common::Status ReframeTemplateSearch(const InsSample& ins, const track::PosePrior& prior,
                                       FrameOutcome* out);
  common::Status CheckCandidate(const features::FrameFeatures& features, const InsSample& ins,
                                const track::PosePrior& prior, const search::TemplateSearchStep& st,
                                FrameOutcome* out);

  cache::TileCache* cache_;  // the search is built from it (again, when flown out of it)
  common::PinholeIntrinsics camera_;
  common::CameraMount mount_;
  NavigatorOptions o_;
  track::OnboardLocator locator_;
  recorder::FlightJournal journal_;
  std::unique_ptr<search::WideAreaSearch> search_;
  std::unique_ptr<search::TemplateSearch> template_search_;
  // The last frame's passed check (templates), which the next one must confirm.
  bool pending_check_ = false;
  common::Geodetic pending_body_, pending_ins_;
  double search_agl_m_ = 0;  // the aircraft's height above the search extent's landmarks
  std::vector<common::TileId> search_damaged_;
  // The previous frame's INS solution (the search's INS delta).
  bool has_previous_ = false;
  InsSample previous_;
  // The navigation solution, and tracking's lock on it.
  fusion::MultipleModelFilter filter_;
  int frames_since_fix_ = 1 << 20;
  // The INS attitude error (rad, r/p/y) the solution had taken out of this frame's prior.
  Eigen::Vector3d attitude_correction_ = Eigen::Vector3d::Zero();
  common::Geodetic last_nav_position_;  // the solution after the previous frame
  Eigen::Matrix3d last_nav_cov_ = Eigen::Matrix3d::Zero();
  CameraCheck camera_check_;  // over every fix of the flight
};

}  // namespace navmark::client
