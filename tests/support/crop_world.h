// A flat world for driving the onboard navigator without the simulator (the onboard-only build
// has none): a nadir camera, level and north up, at the height where its pixel covers the world
// image's pixel, sees a crop of that image. Landmarks lie on the local tangent plane of the
// world's corner, where the crop geometry is exact to well under a metre over 5 km.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "client/navigator.h"
#include "common/camera.h"
#include "common/descriptor_kind.h"
#include "common/geodesy.h"
#include "navmark/v1/tiles.pb.h"
#include "support/test_files.h"

namespace navmark::testing {

class CropWorld {
 public:
  static constexpr int kZoom = 14;
  static constexpr double kGsd = 2.4;   // m per pixel of the world image and of the camera
  static constexpr double kAgl = 1200;  // camera height above the world's plane
  static constexpr int kSide = 2000;    // world image, pixels: 4.8 x 4.8 km

  // The world image (MakeTexture(kSide, kSide, seed)) and a 640 x 480 camera.
  explicit CropWorld(uint64_t seed);
  // The test program's world of seed 91 with its landmarks of `kind` in the cache (BRISK at
  // the image's keypoints, NavRank from their response; templates as ingest makes them,
  // NavRank 64): made on first use, removed at exit.
  static const CropWorld& WithLandmarks(common::DescriptorKind kind);

  // The navigator's options for this world's cache (its zoom and query, every landmark of the
  // footprint), landmarks of `kind`, starting with the wide-area search or not.
  client::NavigatorOptions Navigation(common::DescriptorKind kind, bool search) const;
  // Ground at world pixel (u, v): north up, east right; `down` below the plane.
  common::Geodetic Ground(double u, double v, double down = 0) const;
  // Landmarks at keypoints of the world image (their descriptors' rows) into a tile cache at
  // kZoom for `kind`, NavRank navrank[i]; the cache is cache_dir(), its query query().
  void FillCache(const std::vector<cv::KeyPoint>& keypoints, const cv::Mat& descriptors,
                 v1::DescriptorKind kind, const std::vector<uint8_t>& navrank);

  struct Frame {
    common::Geodetic truth;  // the body (camera) position
    cv::Mat grey;
    client::InsSample ins;
  };
  // The frame whose crop's top-left is world pixel (u0, v0), seeing `view` (the crop, or what
  // the test makes of it) with read-out noise (2 grey levels, from `rng`); the INS `ins_off`
  // (north, east m) off the truth with sigma `sigma` m and a delta it believes exact.
  Frame Shot(int u0, int v0, const cv::Mat& view, Eigen::Vector2d ins_off, double sigma,
             cv::RNG& rng) const;

  const cv::Mat& image() const { return image_; }
  const common::PinholeIntrinsics& camera() const { return cam_; }
  const v1::TileQuery& query() const { return query_; }
  const std::string& cache_dir() const { return cache_dir_; }
  const TempDir& dir() const { return dir_; }

 private:
  TempDir dir_;
  cv::Mat image_;
  common::PinholeIntrinsics cam_;
  common::Geodetic corner_{common::DegToRad(47.05), common::DegToRad(-99.1), 480};
  v1::TileQuery query_;
  std::string cache_dir_;
};

}  // namespace navmark::testing
