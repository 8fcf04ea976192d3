#include "support/crop_world.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <memory>
#include <opencv2/features2d.hpp>

#include "client/cache/tile_cache.h"
#include "common/tiles.h"
#include "features/template_patch.h"

namespace navmark::testing {

CropWorld::CropWorld(uint64_t seed) : image_(MakeTexture(kSide, kSide, seed)) {
  cam_ = common::PinholeIntrinsics::Centred(640, 480, kAgl / kGsd);
  cache_dir_ = dir_.Path("cache");
}

const CropWorld& CropWorld::WithLandmarks(common::DescriptorKind kind) {
  const auto make = [](common::DescriptorKind kind) {
    auto w = std::make_unique<CropWorld>(91);
    std::vector<cv::KeyPoint> kps;
    cv::Mat desc;
    if (kind == common::DescriptorKind::kTemplate) {
      EXPECT_TRUE(features::ExtractTemplates(w->image(), cv::Mat(), kGsd, {}, &kps, &desc).ok());
      EXPECT_GT(kps.size(), 500u);
      w->FillCache(kps, desc, v1::DESCRIPTOR_KIND_TEMPLATE, std::vector<uint8_t>(kps.size(), 64));
    } else {
      cv::BRISK::create()->detectAndCompute(w->image(), cv::noArray(), kps, desc);
      std::vector<uint8_t> rank;
      for (const auto& k : kps) rank.push_back(uint8_t(std::min(127.0f, k.response)));
      w->FillCache(kps, desc, v1::DESCRIPTOR_KIND_BRISK, rank);
    }
    return w;
  };
  // Each made on first use, destroyed at exit so that its temporary folder is removed.
  if (kind == common::DescriptorKind::kTemplate) {
    static const std::unique_ptr<CropWorld> templates = make(kind);
    return *templates;
  }
  static const std::unique_ptr<CropWorld> brisk = make(common::DescriptorKind::kBrisk);
  return *brisk;
}

client::NavigatorOptions CropWorld::Navigation(common::DescriptorKind kind, bool search) const {
  client::NavigatorOptions o;
  o.kind = kind;
  o.locator.zoom = kZoom;
  o.locator.query = query_;
  o.locator.max_landmarks = 100000;
  o.search = search;
  return o;
}

common::Geodetic CropWorld::Ground(double u, double v, double down) const {
  return common::LocalNed(corner_).FromNed({-v * kGsd, u * kGsd, down});
}

void CropWorld::FillCache(const std::vector<cv::KeyPoint>& kps, const cv::Mat& desc,
                          v1::DescriptorKind kind, const std::vector<uint8_t>& navrank) {
  std::map<uint64_t, v1::GetTileResponse> tiles;
  for (size_t i = 0; i < kps.size(); ++i) {
    const common::Geodetic g = Ground(kps[i].pt.x, kps[i].pt.y);
    const double lat = common::RadToDeg(g.lat), lon = common::RadToDeg(g.lon);
    auto t = common::TileForLonLat(lon, lat, kZoom);
    ASSERT_TRUE(t.ok());
    v1::GetTileResponse& r = tiles[common::PackTileId(*t)];
    r.mutable_tile()->set_z(t->z);
    r.mutable_tile()->set_x(t->x);
    r.mutable_tile()->set_y(t->y);
    r.set_etag("\"1\"");
    auto* l = r.mutable_landmarks();
    l->add_id(int64_t(i) + 1);
    l->add_lat_deg(lat);
    l->add_lon_deg(lon);
    l->add_height_m(g.height);
    l->add_abs_scale_m(float(kps[i].size * kGsd));
    l->add_orientation_deg(0);
    l->add_response(kps[i].response);
    l->mutable_navrank()->push_back(char(navrank[i]));
    l->add_sigma_h_m(1);
    l->add_sigma_v_m(1);
    l->set_descriptor_bytes(uint32_t(desc.cols));
    l->mutable_descriptors()->append(desc.ptr<char>(int(i)), size_t(desc.cols));
  }
  query_.set_kind(kind);
  query_.set_k(100000);
  auto cache = client::cache::TileCache::Open(cache_dir_, int64_t(1) << 32);
  ASSERT_TRUE(cache.ok());
  for (const auto& [key, r] : tiles) ASSERT_TRUE((*cache)->Put(r, query_, 1).ok());
}

CropWorld::Frame CropWorld::Shot(int u0, int v0, const cv::Mat& view, Eigen::Vector2d ins_off,
                                 double sigma, cv::RNG& rng) const {
  Frame fr;
  fr.truth = Ground(u0 + cam_.cx, v0 + cam_.cy, -kAgl);
  cv::Mat noise(view.size(), CV_16S), noisy;
  rng.fill(noise, cv::RNG::NORMAL, 0, 2);
  view.convertTo(noisy, CV_16S);
  noisy += noise;
  noisy.convertTo(fr.grey, CV_8U);
  const common::Geodetic ins = common::LocalNed(fr.truth).FromNed({ins_off.x(), ins_off.y(), 0});
  fr.ins.lat_deg = common::RadToDeg(ins.lat);
  fr.ins.lon_deg = common::RadToDeg(ins.lon);
  fr.ins.height_m = fr.truth.height;
  fr.ins.var_n_m2 = fr.ins.var_e_m2 = sigma * sigma;
  fr.ins.var_d_m2 = 25;
  fr.ins.sigma_roll_deg = fr.ins.sigma_pitch_deg = fr.ins.sigma_yaw_deg = 0.05;
  fr.ins.dvar_n_m2 = fr.ins.dvar_e_m2 = fr.ins.dvar_d_m2 = 1;
  return fr;
}

}  // namespace navmark::testing
