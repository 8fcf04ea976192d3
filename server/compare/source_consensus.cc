#include "server/compare/source_consensus.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>

namespace navmark::server::compare {

namespace {

constexpr double kMinSigma = 0.05;  // m

int Find(std::vector<int>& parent, int i) {
  while (parent[size_t(i)] != i) i = parent[size_t(i)] = parent[size_t(parent[size_t(i)])];
  return i;
}

}  // namespace

std::vector<SourceShift> SourceConsensus(const std::vector<store::SourceOffset>& offsets) {
  std::map<int, int> index;  // source id -> unknown
  for (const auto& o : offsets) index.emplace(o.source_a, 0), index.emplace(o.source_b, 0);
  std::vector<SourceShift> out;
  for (auto& [id, i] : index) {
    i = int(out.size());
    out.push_back({});
    out.back().source_id = id;
  }
  const int n = int(out.size());
  std::vector<int> parent(static_cast<size_t>(n));
  std::iota(parent.begin(), parent.end(), 0);
  for (const auto& o : offsets) {
    const int a = Find(parent, index[o.source_a]), b = Find(parent, index[o.source_b]);
    parent[size_t(std::max(a, b))] = std::min(a, b);
    ++out[size_t(index[o.source_a])].pairs;
    ++out[size_t(index[o.source_b])].pairs;
  }
  for (int i = 0; i < n; ++i) out[size_t(i)].component = out[size_t(Find(parent, i))].source_id;
  // Per axis: minimise sum w (x_b - x_a - o)^2 subject to each component's sum of x being zero,
  // by the normal equations with one Lagrange multiplier per component.
  std::map<int, int> components;
  for (const auto& s : out) components.emplace(s.component, int(components.size()));
  const int m = int(components.size());
  for (int axis = 0; axis < 2; ++axis) {
    Eigen::MatrixXd K = Eigen::MatrixXd::Zero(n + m, n + m);
    Eigen::VectorXd rhs = Eigen::VectorXd::Zero(n + m);
    for (const auto& o : offsets) {
      const double sigma = std::max(kMinSigma, axis == 0 ? o.sigma_north_m : o.sigma_east_m);
      const double w = 1 / (sigma * sigma);
      const double d = axis == 0 ? o.offset_north_m : o.offset_east_m;
      const int a = index[o.source_a], b = index[o.source_b];
      K(a, a) += w, K(b, b) += w, K(a, b) -= w, K(b, a) -= w;
      rhs(b) += w * d, rhs(a) -= w * d;
    }
    for (int i = 0; i < n; ++i) {
      const int c = n + components[out[size_t(i)].component];
      K(i, c) = K(c, i) = 1;
    }
    const Eigen::MatrixXd Kinv = K.inverse();
    const Eigen::VectorXd x = Kinv * rhs;
    for (int i = 0; i < n; ++i) {
      out[size_t(i)].north_east[axis] = x(i);
      out[size_t(i)].sigma[axis] = std::sqrt(std::max(0.0, Kinv(i, i)));
    }
  }
  for (const auto& o : offsets) {
    auto& a = out[size_t(index[o.source_a])];
    auto& b = out[size_t(index[o.source_b])];
    const double miss =
        (b.north_east - a.north_east - Eigen::Vector2d(o.offset_north_m, o.offset_east_m)).norm();
    a.misclosure_m = std::max(a.misclosure_m, miss);
    b.misclosure_m = std::max(b.misclosure_m, miss);
  }
  return out;
}

}  // namespace navmark::server::compare
