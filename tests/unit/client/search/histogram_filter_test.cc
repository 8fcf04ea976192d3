// The wide-area search's histogram filter on small synthetic grids (§4.3): a known motion moves
// the posterior where the INS delta says; a uniform likelihood leaves the prior unchanged apart
// from the motion blur; every step keeps the total probability at one; and the grid and its
// zoom are what §4.2 prescribes.
#include "client/search/histogram_filter.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <opencv2/imgproc.hpp>

namespace navmark::client::search {
namespace {

constexpr double kLat = 40.2, kLon = -112.9;  // Dugway, where the seed flew

SearchGrid Grid(double sigma_m = 8000, int zoom = 15) {
  auto g = SearchGrid::Around(kLat, kLon, sigma_m, sigma_m, zoom);
  EXPECT_TRUE(g.ok()) << g.status().ToString();
  return *g;
}

double Sum(const std::vector<double>& v) { return std::accumulate(v.begin(), v.end(), 0.0); }

// A posterior that is all on one cell.
void Spike(HistogramFilter& f, int cell) {
  std::vector<double> l(f.grid().size(), 0.0);
  l[cell] = 1;
  ASSERT_TRUE(f.Update(l, 1e-300).ok());
  ASSERT_NEAR(f.posterior()[cell], 1, 1e-12);
}

TEST(SearchGrid, CoversThreeSigmaAtTheFootprintZoom) {
  // The seed's Dugway setting: ~1700 m AGL, 800 x 800 m footprint -> zoom 15 (930 m tiles).
  common::PinholeIntrinsics k = common::PinholeIntrinsics::FromFocalLength(50, 7.4, 2048, 2048);
  auto z = SearchZoom(k, 1700, kLat);
  ASSERT_TRUE(z.ok());
  EXPECT_EQ(*z, 15);
  EXPECT_NEAR(TileEdgeMeters(15, kLat), 930, 10);
  // Twice as high, twice the footprint: one zoom coarser.
  EXPECT_EQ(*SearchZoom(k, 3400, kLat), 14);

  const SearchGrid g = Grid(8000, 15);
  // 3 sigma each way = 48 km, i.e. ~52 tiles of 930 m, plus partial tiles at the edges.
  EXPECT_GE(g.cols(), 52);
  EXPECT_LE(g.cols(), 54);
  EXPECT_GE(g.rows(), 52);
  EXPECT_LE(g.rows(), 54);
  const int centre = g.CellOf(kLat, kLon);
  ASSERT_GE(centre, 0);
  const auto b = g.Bounds(centre);
  EXPECT_TRUE(kLat >= b.min_lat && kLat <= b.max_lat && kLon >= b.min_lon && kLon <= b.max_lon);
  EXPECT_EQ(g.CellOf(kLat + 1, kLon), -1);  // 111 km north: outside
}

TEST(HistogramFilter, KnownMotionMovesThePosterior) {
  const SearchGrid g = Grid();
  HistogramFilter f(g);
  const int r = g.rows() / 2, c = g.cols() / 2;
  Spike(f, r * g.cols() + c);
  // Two cells north, three east, no uncertainty, nothing entering: the spike moves exactly there.
  ASSERT_TRUE(f.Predict(2 * g.cell_m(), 3 * g.cell_m(), 0, 0, /*entering=*/0).ok());
  EXPECT_EQ(f.Peak(), (r - 2) * g.cols() + (c + 3));
  EXPECT_NEAR(f.PeakMass(), 1, 1e-6);
  // Half a cell south splits it evenly between two rows.
  ASSERT_TRUE(f.Predict(-0.5 * g.cell_m(), 0, 0, 0, 0).ok());
  EXPECT_NEAR(f.posterior()[(r - 2) * g.cols() + c + 3], 0.5, 1e-6);
  EXPECT_NEAR(f.posterior()[(r - 1) * g.cols() + c + 3], 0.5, 1e-6);
  // A whole cell east brings one new column in from outside the grid on the west, at
  // `entering` times the uniform probability before normalisation.
  ASSERT_TRUE(f.Predict(0, g.cell_m(), 0, 0, /*entering=*/0.5).ok());
  const double fill = 0.5 / g.size();
  const double expect = fill / (1 + fill * g.rows());
  EXPECT_NEAR(f.posterior()[0], expect, 1e-12);
  EXPECT_NEAR(f.posterior()[1], 0, 1e-15);
  EXPECT_NEAR(f.posterior()[(r - 1) * g.cols() + c + 4], 0.5 / (1 + fill * g.rows()), 1e-9);
  EXPECT_NEAR(f.posterior()[(r - 2) * g.cols() + c + 4], 0.5 / (1 + fill * g.rows()), 1e-9);
}

// One frame's INS delta is often a fiftieth of a cell: fifty such steps must move the mass
// half a cell (OpenCV's warpAffine quantises shifts to 1/32 cell and moved nothing here).
TEST(HistogramFilter, SmallMotionsAddUp) {
  const SearchGrid g = Grid();
  HistogramFilter f(g);
  const int r = g.rows() / 2, c = g.cols() / 2;
  Spike(f, r * g.cols() + c);
  for (int i = 0; i < 50; ++i) ASSERT_TRUE(f.Predict(0, 0.01 * g.cell_m(), 0, 0, 0).ok());
  double mean_col = 0, mass = 0;
  for (int cc = 0; cc < g.cols(); ++cc) {
    mean_col += cc * f.posterior()[size_t(r * g.cols() + cc)];
    mass += f.posterior()[size_t(r * g.cols() + cc)];
  }
  EXPECT_NEAR(mass, 1, 1e-9);
  EXPECT_NEAR(mean_col - c, 0.5, 1e-9);
}

TEST(HistogramFilter, MotionUncertaintyBlursAsItsCovariance) {
  const SearchGrid g = Grid();
  HistogramFilter f(g);
  const int r = g.rows() / 2, c = g.cols() / 2;
  Spike(f, r * g.cols() + c);
  const double sigma_cells = 2.0;
  const double var = std::pow(sigma_cells * g.cell_m(), 2);
  ASSERT_TRUE(f.Predict(0, 0, var, var).ok());
  // The spread of the posterior along a row is the motion sigma.
  double m2 = 0, mass = 0;
  for (int cc = 0; cc < g.cols(); ++cc) {
    for (int rr = 0; rr < g.rows(); ++rr) {
      const double p = f.posterior()[rr * g.cols() + cc];
      m2 += p * (cc - c) * (cc - c);
      mass += p;
    }
  }
  EXPECT_NEAR(std::sqrt(m2 / mass), sigma_cells, 0.1);
  EXPECT_NEAR(Sum(f.posterior()), 1, 1e-12);
}

TEST(HistogramFilter, UniformLikelihoodLeavesThePriorApartFromTheBlur) {
  const SearchGrid g = Grid(4000);
  HistogramFilter f(g);
  // An arbitrary smooth-ish prior.
  std::vector<double> shape(g.size());
  for (int i = 0; i < g.size(); ++i) shape[i] = 1 + std::sin(i * 0.37) * std::cos(i * 0.11);
  ASSERT_TRUE(f.Update(shape, 1e-9).ok());
  const std::vector<double> prior = f.posterior();
  // Update with a uniform likelihood: unchanged.
  ASSERT_TRUE(f.Update(std::vector<double>(g.size(), 3.0), 1e-9).ok());
  for (int i = 0; i < g.size(); ++i) EXPECT_NEAR(f.posterior()[i], prior[i], 1e-15);
  // Predict without motion, then uniform: exactly the prior blurred by the motion kernel.
  const double s = 1.5 * g.cell_m();
  ASSERT_TRUE(f.Predict(0, 0, s * s, s * s).ok());
  ASSERT_TRUE(f.Update(std::vector<double>(g.size(), 1.0), 1e-9).ok());
  cv::Mat expect(g.rows(), g.cols(), CV_64F, const_cast<double*>(prior.data()));
  cv::Mat blurred;
  cv::GaussianBlur(expect, blurred, {13, 13}, 1.5, 1.5, cv::BORDER_REFLECT);
  blurred /= cv::sum(blurred)[0];
  for (int i = 0; i < g.size(); ++i) {
    EXPECT_NEAR(f.posterior()[i], blurred.at<double>(i / g.cols(), i % g.cols()), 1e-12);
  }
}

TEST(HistogramFilter, BayesAndNormalisation) {
  const SearchGrid g = Grid(3000);
  HistogramFilter f(g);
  EXPECT_NEAR(Sum(f.posterior()), 1, 1e-12);
  EXPECT_NEAR(f.posterior()[0], 1.0 / g.size(), 1e-15);  // uniform at t0
  std::vector<double> l(g.size(), 0.0);
  l[5] = 4;
  l[9] = 2;
  ASSERT_TRUE(f.Update(l, 0.01).ok());
  // Posterior proportional to prior x likelihood (floored): cells 5 and 9 in ratio 2.
  EXPECT_NEAR(f.posterior()[5] / f.posterior()[9], 2, 1e-12);
  EXPECT_NEAR(f.posterior()[9] / f.posterior()[0], 200, 1e-9);
  EXPECT_NEAR(Sum(f.posterior()), 1, 1e-12);
  // A move that carries everything off the grid still leaves a distribution.
  ASSERT_TRUE(f.Predict(1e7, 0, 0, 0).ok());
  EXPECT_NEAR(Sum(f.posterior()), 1, 1e-12);
  // Bad input is refused and changes nothing.
  const auto before = f.posterior();
  EXPECT_FALSE(f.Update(std::vector<double>(3, 1.0), 0.1).ok());
  l[0] = std::nan("");
  EXPECT_FALSE(f.Update(l, 0.1).ok());
  EXPECT_FALSE(f.Update(std::vector<double>(g.size(), 1.0), 0).ok());
  EXPECT_FALSE(f.Predict(0, 0, -1, 0).ok());
  EXPECT_EQ(f.posterior(), before);
}

}  // namespace
}  // namespace navmark::client::search
