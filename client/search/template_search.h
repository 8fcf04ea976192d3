// Wide-area search over template landmarks: where over thousands of km^2 is the camera looking,
// when the map is of another year? Keypoint descriptors do not survive the years (docs/operator.md,
// "Across years"); the oriented gradients the templates are tracked with do. So, as the Mars 2020
// Lander Vision System's coarse stage correlates the whole descent image, projected onto the
// ground with the altitude and attitude, against the map over the whole prior (Johnson et al.,
// AIAA SciTech 2022):
//  * the map: the cached templates (32 x 32 north-up patches) pasted into one mosaic of the
//    search extent at a coarse pixel size (about a fortieth of the footprint), where no template
//    lies (water, one crop) marked unknown, and its oriented-gradient channels (CFOG, Ye et al.
//    2019, adjacent directions summed: 4), cut into blocks whose spectra are computed once;
//  * each frame: resampled onto the ground, north up, at that pixel size with the INS attitude
//    and height, its channels correlated with every block the posterior still needs (overlap-
//    save FFT), normalised by the map's energy under the frame (NCC);
//  * the likelihood of a cell (the analogue of eq. 83-84): the cell's best NCC, as a z-score
//    against the frame's own surface (median and MAD), through exp(kappa z); the histogram filter
//    carries the posterior by the INS delta and multiplies it (eq. 82).
// The geometric check and the handover are the navigator's: fine template tracking at the best
// shift of the peak cell (client/navigator.h).
#pragma once

#include <Eigen/Core>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "client/search/histogram_filter.h"
#include "client/search/search_grid.h"
#include "common/camera.h"
#include "common/camera_pose.h"
#include "common/geodesy.h"
#include "common/status.h"
#include "common/stopwatch.h"
#include "features/channel_kind.h"
#include "navmark/v1/tiles.pb.h"

namespace navmark::client::search {

struct TemplateSearchOptions {
  // Map pixel size (m); 0: the short side of the nadir footprint over `footprint_px`, and at
  // least twice the templates' own pixel size.
  double gsd_m = 0;
  double footprint_px = 40;
  int block_px = 384;   // map pixels per block side (each block's spectra: 4 N^2 floats)
  double kappa = 1.0;   // likelihood exp(kappa z): how far one frame's evidence is trusted
  double floor = 1e-6;  // likelihood floor, relative to the best cell
  // Blocks whose cells all hold less than this times the peak's posterior are not correlated.
  double support = 1e-7;
  double max_off_nadir_deg = 60;
  // A frame whose channels' mean length per pixel is below this is featureless (cloud, water):
  // no evidence, the posterior only moves (textured ground: 0.6-1; sensor noise alone: < 0.2).
  double min_structure = 0.3;
  // Shifts where less than this share of the frame's box lies on known map are not scored.
  double min_known = 0.1;
  // The channels correlated, for the map and the frames (features/channel_kind.h).
  features::ChannelKind channels = features::ChannelKind::kCfog;
};

struct TemplateSearchStep {
  int peak = -1;
  double peak_mass = 0;
  double likelihood_ms = 0;  // rectification, correlation and binning
  int blocks = 0;            // blocks correlated this frame
  int cells = 0;             // cells that got a score
  double peak_z = 0;         // the peak cell's z-score this frame
  double structure = 0;      // the frame's mean channel length (TemplateSearchOptions)
  // Where the peak cell's best shift puts the body (nadir) and the ground under the image
  // centre (degrees); valid when `has_candidate`.
  bool has_candidate = false;
  double body_lat_deg = 0, body_lon_deg = 0, centre_lat_deg = 0, centre_lon_deg = 0;
};

class TemplateSearch {
 public:
  // The map over `grid` from the template landmarks of `tiles` (any tiles; the landmarks
  // outside the grid are ignored), for `camera` at `agl_m` above the terrain, whose height
  // `terrain_m` the caller gives (on board: track/terrain.h). FAILED_PRECONDITION when no
  // template lies in the extent.
  static common::StatusOr<std::unique_ptr<TemplateSearch>> Create(
      const SearchGrid& grid, const std::vector<const v1::LandmarkColumns*>& tiles,
      const common::PinholeIntrinsics& camera, double terrain_m, double agl_m,
      TemplateSearchOptions options = {});

  // One frame (8-bit grey) seen from `body` with `attitude` (the INS's); first the posterior
  // moves by the INS delta since the previous frame (north, east metres and their variances).
  common::StatusOr<TemplateSearchStep> Step(const cv::Mat& grey,
                                            const common::PinholeIntrinsics& camera,
                                            const common::CameraMount& mount,
                                            const common::Geodetic& body,
                                            const common::Attitude& attitude, double delta_n_m,
                                            double delta_e_m, double var_n_m2, double var_e_m2);

  // Multiplies the posterior by a Gaussian around a position known otherwise (a fine fix):
  // sigma metres, floored at `floor` so that the search can still leave it.
  void Observe(double lat_deg, double lon_deg, double sigma_m, double floor = 1e-4);
  // Back to a Gaussian around a position (the last fix carried by the INS) with a covariance,
  // every cell at least `floor` of the peak: the search after tracking lost its lock.
  void Restart(double lat_deg, double lon_deg, double sigma_n_m, double sigma_e_m,
               double floor = 1e-3);

  const HistogramFilter& filter() const { return filter_; }
  double gsd_m() const { return gsd_; }
  double terrain_height_m() const { return terrain_h_; }
  cv::Size map_size() const { return size_; }
  double extent_km2() const { return size_.area() * gsd_ * gsd_ / 1e6; }
  // Share of the grid's cells whose ground holds no template (uncached or featureless).
  double unmapped_fraction() const { return unmapped_; }
  size_t memory_bytes() const;
  double build_ms() const { return build_ms_; }

 private:
  struct Block {
    cv::Point origin;               // map pixel of the block's (0, 0)
    std::vector<cv::Mat> spectrum;  // per channel, N x N, CCS
    std::vector<int> cells;         // cells any of its shifts can put the image centre in
  };
  struct Placed;
  TemplateSearch(const SearchGrid& grid, TemplateSearchOptions o) : filter_(grid), o_(o) {}
  // Create's stages, in order: the local frame, the templates in the grid and the map's pixel
  // size and extent; the mosaic, its channels and their sums (returned, with the known mask
  // `ok`); each map pixel's cell; the blocks' spectra; the cells' bounds.
  common::StatusOr<std::vector<Placed>> PlaceTemplates(
      const SearchGrid& grid, const std::vector<const v1::LandmarkColumns*>& tiles,
      const common::PinholeIntrinsics& camera, double agl_m);
  std::vector<cv::Mat> BuildMap(const std::vector<Placed>& placed, cv::Mat* ok);
  void MapCells(const SearchGrid& grid, const cv::Mat& ok);
  void BuildBlocks(const SearchGrid& grid, const std::vector<cv::Mat>& ch, const cv::Mat& ok,
                   const common::PinholeIntrinsics& camera, double agl_m);
  void BoundCells(const SearchGrid& grid);
  // Step's stages: the frame's window (none when it holds no evidence: no ground, cloud; the
  // structure measured into `out`), its correlation with the blocks, the cells' likelihoods
  // (returns how many cells were scored).
  struct FrameWindow;
  struct CellScores;
  std::optional<FrameWindow> Window(const cv::Mat& grey, const common::PinholeIntrinsics& camera,
                                    const common::CameraMount& mount, const common::Geodetic& body,
                                    const common::Attitude& attitude, double agl,
                                    const common::Stopwatch& clock, TemplateSearchStep* out) const;
  CellScores Correlate(const FrameWindow& win) const;
  int Likelihoods(const CellScores& scores, std::vector<double>* z, std::vector<double>* lik) const;
  Eigen::Vector2d PixelToNe(const Eigen::Vector2d& uv) const;
  Eigen::Vector2d NeToPixel(const Eigen::Vector2d& ne) const;
  void Gaussian(double lat_deg, double lon_deg, double sn, double se, double floor, bool multiply);

  HistogramFilter filter_;
  TemplateSearchOptions o_;
  std::unique_ptr<common::LocalNed> local_;  // at the grid's centre, on the ellipsoid
  double gsd_ = 0, terrain_h_ = 0, unmapped_ = 0, build_ms_ = 0;
  double north0_ = 0, east0_ = 0;  // map pixel (0, 0)
  cv::Size size_;
  int apron_ = 0, n_ = 0;  // the largest frame (map pixels) and the DFT size
  cv::Mat s0_, s1_, s2_;   // per map pixel: known (0|1), sum of the channels, of their squares
  cv::Mat cell_of_;        // CV_32S: the grid cell of each map pixel (-1 outside)
  std::vector<Block> blocks_;
  std::vector<Eigen::Vector2d> cell_lo_, cell_hi_;  // cells' south-west, north-east corners (N, E)
};

}  // namespace navmark::client::search
