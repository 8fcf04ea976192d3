// Template matching in a rectified frame, where a template's window reaches the frame's edge:
// the correlation is over the ground only (the support), so a template the frame sees only in
// part is found where it is, not pulled inwards by the zeros beyond the edge.
#include "client/match/template_matcher.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "features/channel_kind.h"
#include "support/test_files.h"

namespace navmark::client::match {
namespace {

constexpr int kSide = 400;

struct Case {
  cv::Mat grid, support;
  std::vector<TemplateChannels> channels;
  std::vector<Eigen::Vector2d> truth;  // each template's centre in the grid
};

// Templates cut from `image` with their inner window's first column or row `outside` pixels
// beyond the support, whose edge is at column (or row) `edge`: the frame sees the image from
// there on. The prediction is `offset` from the truth.
Case EdgeCase(const cv::Mat& image, features::ChannelKind kind, bool columns, int edge,
              int outside) {
  Case c;
  cv::Mat valid(image.size(), CV_8U, cv::Scalar(0));
  if (columns) {
    valid.colRange(edge, image.cols).setTo(255);
  } else {
    valid.rowRange(edge, image.rows).setTo(255);
  }
  cv::Mat seen = cv::Mat::zeros(image.size(), CV_8U);
  image.copyTo(seen, valid);
  features::ChannelImage(kind, seen, valid, 2.0, &c.grid, &c.support);
  // The support's first column (row): the channels reach this far across the edge.
  int first = edge;
  while (columns ? c.support.at<uint8_t>(kSide / 2, first) == 0
                 : c.support.at<uint8_t>(first, kSide / 2) == 0) {
    ++first;
  }
  constexpr int b = TemplateChannels::kBorder;
  for (int along = 40; along + 40 < kSide; along += 16) {
    // The inner window's first column (row) is `outside` before the support's.
    const int start = first - outside - b;
    const cv::Rect patch =
        columns ? cv::Rect(start, along, 32, 32) : cv::Rect(along, start, 32, 32);
    const cv::Mat bytes = image(patch).clone();
    TemplateChannels t = TemplateChannelsFromPatch(bytes.data, kind);
    if (t.flat) continue;
    c.channels.push_back(std::move(t));
    c.truth.emplace_back(patch.x + 15.5, patch.y + 15.5);
  }
  return c;
}

// Mean and worst error across the edge (columns: x; rows: y) of the matches found.
struct EdgeError {
  double mean = 0, worst = 0;
  int found = 0, templates = 0;
};

EdgeError Match(const Case& c, bool columns, const Eigen::Vector2d& offset) {
  std::vector<const TemplateChannels*> t;
  std::vector<Eigen::Vector2d> predicted;
  for (size_t i = 0; i < c.channels.size(); ++i) {
    t.push_back(&c.channels[i]);
    predicted.push_back(c.truth[i] + offset);
  }
  TemplateMatchOptions o;
  o.radius_px = 3;
  o.fine_radius_px = 3;
  const TemplateMatchResult r = MatchTemplates(c.grid, c.support, t, predicted, o);
  EdgeError e;
  e.templates = int(c.channels.size());
  for (const TemplateMatch& m : r.matches) {
    const Eigen::Vector2d d = m.grid - c.truth[size_t(m.index)];
    const double across = columns ? d.x() : d.y();
    e.mean += across;
    e.worst = std::max(e.worst, std::abs(across));
    ++e.found;
  }
  if (e.found) e.mean /= e.found;
  return e;
}

class TemplateMatcherAtTheEdge : public ::testing::TestWithParam<features::ChannelKind> {};

TEST_P(TemplateMatcherAtTheEdge, FindsATemplateTheFrameSeesInPartWhereItIs) {
  cv::Mat image = navmark::testing::MakeTexture(kSide, kSide, 7);
  cv::GaussianBlur(image, image, cv::Size(0, 0), 1.0);
  // A window may hold 10 % beyond the ground (min_valid 0.9): 1 and 2 of its 28 columns.
  for (const bool columns : {true, false}) {
    for (const int outside : {1, 2}) {
      SCOPED_TRACE(std::string(columns ? "left edge, " : "top edge, ") + std::to_string(outside) +
                   " px beyond it");
      const Case c = EdgeCase(image, GetParam(), columns, 100, outside);
      ASSERT_GE(c.channels.size(), 15u);
      // Predicted where it is, and off by a pixel or so inwards (outwards, more of the window
      // would lie beyond the ground than the placement allows).
      for (const Eigen::Vector2d& offset : {Eigen::Vector2d(0, 0), Eigen::Vector2d(1.3, 0.7)}) {
        const EdgeError e = Match(c, columns, offset);
        // Nearly every one is found: the window beyond the ground is left out, not refused.
        EXPECT_GE(e.found, e.templates * 8 / 10);
        // Counted as ground, the zeros beyond the edge pulled these 0.1-0.3 px inwards (+).
        EXPECT_LT(std::abs(e.mean), 0.03) << e.found << " found";
        EXPECT_LT(e.worst, 0.12);
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(BothChannels, TemplateMatcherAtTheEdge,
                         ::testing::Values(features::ChannelKind::kCfog,
                                           features::ChannelKind::kOrientation),
                         [](const auto& info) {
                           return std::string(features::ChannelKindName(info.param));
                         });

TEST(TemplateMatcher, RefusesAWindowTooLittleOfWhichIsGround) {
  cv::Mat image = navmark::testing::MakeTexture(kSide, kSide, 8);
  cv::GaussianBlur(image, image, cv::Size(0, 0), 1.0);
  // 5 of the inner window's 28 columns beyond the support: 18 % of it, more than 10 %.
  const Case c = EdgeCase(image, features::ChannelKind::kCfog, true, 100, 5);
  ASSERT_FALSE(c.channels.empty());
  const EdgeError e = Match(c, true, Eigen::Vector2d::Zero());
  EXPECT_EQ(e.found, 0);
}

}  // namespace
}  // namespace navmark::client::match
