// Locally optimised RANSAC (Chum, Matas & Kittler 2003, "Locally optimized RANSAC"): random
// minimal samples give hypotheses; each new best is re-estimated from all its inliers (the
// local optimisation) and re-scored; the number of iterations adapts to the inlier ratio for
// the requested confidence. One template for every estimator with this calling convention:
//
//   struct Estimator {
//     using Model = ...;
//     static constexpr int kMinimalSample = ...;
//     // Appends 0 or more models fitted to the sample (indices into the data).
//     void Minimal(const std::vector<int>& sample, std::vector<Model>* models) const;
//     // Least-squares model from many points (the local optimisation); false if it fails.
//     bool NonMinimal(const std::vector<int>& points, const Model& start, Model* out) const;
//     double Residual(const Model& m, int i) const;  // e.g. reprojection error in px
//     int size() const;
//   };
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <random>
#include <vector>

namespace navmark::client::pose {

struct RansacOptions {
  double threshold = 3;       // residual bound of an inlier
  double confidence = 0.999;  // of having drawn one all-inlier sample
  int min_iterations = 50;
  int max_iterations = 5000;
  uint64_t seed = 1;
};

template <typename Model>
struct RansacResult {
  bool found = false;
  Model model;
  std::vector<int> inliers;
  int iterations = 0;
};

template <typename Estimator>
RansacResult<typename Estimator::Model> LoRansac(const Estimator& est, const RansacOptions& o) {
  using Model = typename Estimator::Model;
  RansacResult<Model> best;
  const int n = est.size();
  const int m = Estimator::kMinimalSample;
  if (n < m) return best;
  std::mt19937_64 rng(o.seed);
  std::vector<int> sample(m), idx(n);
  std::iota(idx.begin(), idx.end(), 0);
  std::vector<Model> models;
  auto inliers_of = [&](const Model& model, std::vector<int>* in) {
    in->clear();
    for (int i = 0; i < n; ++i) {
      if (est.Residual(model, i) <= o.threshold) in->push_back(i);
    }
  };
  int needed = o.max_iterations;
  std::vector<int> in;
  for (int it = 0; it < std::max(o.min_iterations, needed) && it < o.max_iterations; ++it) {
    best.iterations = it + 1;
    // Partial Fisher-Yates: m distinct indices.
    for (int k = 0; k < m; ++k) {
      std::uniform_int_distribution<int> pick(k, n - 1);
      std::swap(idx[k], idx[pick(rng)]);
      sample[k] = idx[k];
    }
    models.clear();
    est.Minimal(sample, &models);
    for (const Model& h : models) {
      inliers_of(h, &in);
      if (in.size() <= best.inliers.size() || int(in.size()) < m) continue;
      // Local optimisation: refit to the inliers while that gains inliers.
      Model cur = h;
      std::vector<int> cur_in = in;
      for (int lo = 0; lo < 4; ++lo) {
        Model refit;
        if (!est.NonMinimal(cur_in, cur, &refit)) break;
        std::vector<int> refit_in;
        inliers_of(refit, &refit_in);
        if (refit_in.size() < cur_in.size()) break;
        const bool grew = refit_in.size() > cur_in.size();
        cur = refit;
        cur_in.swap(refit_in);
        if (!grew) break;
      }
      best.found = true;
      best.model = cur;
      best.inliers = cur_in;
      const double w = double(best.inliers.size()) / n;
      const double p_fail = 1 - std::pow(w, m);
      needed = p_fail <= 1e-12 ? 0 : int(std::ceil(std::log(1 - o.confidence) / std::log(p_fail)));
    }
  }
  return best;
}

}  // namespace navmark::client::pose
