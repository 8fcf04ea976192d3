#include "geodata/image_source.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "geodata/gdal_util.h"

namespace navmark::geodata {
using common::Status;

common::StatusOr<ImageSource> ImageSource::Open(GDALDataset& ds, int band,
                                                const std::string& what) {
  QuietGdalErrors quiet;
  ImageSource s;
  s.ds_ = &ds;
  s.what_ = what;
  const int count = ds.GetRasterCount();
  if (count < 1) return common::InvalidArgument(what + " has no raster band");
  if (band < kLuminance || band > count) {
    return common::InvalidArgument("band " + std::to_string(band) + " does not exist: " + what +
                                   " has " + std::to_string(count) + " band(s), numbered from 1");
  }
  if (band > 0) {
    s.bands_ = {band};
    s.weights_ = {1.0};
    s.description_ = "band " + std::to_string(band);
  } else {
    // Red, green and blue by the raster's colour labels; asked for luminance explicitly,
    // bands 1-3 when it labels none (NAIP labels only band 1).
    int r = 0, g = 0, b = 0;
    for (int i = 1; i <= count; ++i) {
      switch (ds.GetRasterBand(i)->GetColorInterpretation()) {
        case GCI_RedBand:
          r = r ? r : i;
          break;
        case GCI_GreenBand:
          g = g ? g : i;
          break;
        case GCI_BlueBand:
          b = b ? b : i;
          break;
        default:
          break;
      }
    }
    if (band == kLuminance && !(r && g && b)) {
      if (count < 3) {
        return common::InvalidArgument(what + " has " + std::to_string(count) +
                                       " band(s): luminance needs red, green and blue");
      }
      r = 1, g = 2, b = 3;
    }
    if (r && g && b) {
      s.bands_ = {r, g, b};
      s.weights_ = {0.299, 0.587, 0.114};  // ITU-R BT.601 luma
      s.description_ = "luminance of bands " + std::to_string(r) + "," + std::to_string(g) + "," +
                       std::to_string(b) + " (R,G,B)";
    } else {
      s.bands_ = {1};
      s.weights_ = {1.0};
      s.description_ = count >= 3 ? "band 1 (no band is labelled red, green and blue; "
                                    "--band luminance takes bands 1-3)"
                                  : "band 1";
    }
  }
  for (int b : s.bands_) {
    GDALRasterBand* rb = ds.GetRasterBand(b);
    Stretch st;
    if (rb->GetRasterDataType() != GDT_Byte) {
      double mn, mx, mean, sd;
      if (rb->ComputeStatistics(TRUE, &mn, &mx, &mean, &sd, nullptr, nullptr) != CE_None) {
        return common::DataLoss("cannot read band " + std::to_string(b) + " of " + what + ": " +
                                LastGdalError() + " (the file may be truncated or corrupt)");
      }
      const double lo = std::max(mn, mean - 3 * sd), hi = std::min(mx, mean + 3 * sd);
      st.offset = lo;
      st.scale = hi > lo ? 255.0 / (hi - lo) : 1.0;
      s.description_ += ", stretched " + std::to_string(lo) + ".." + std::to_string(hi);
    }
    s.stretch_.push_back(st);
  }
  return s;
}

Status ImageSource::Read(const Window& w, cv::Mat* grey, cv::Mat* mask) const {
  QuietGdalErrors quiet;
  cv::Mat acc(w.height, w.width, CV_32F, cv::Scalar(0));
  *mask = cv::Mat(w.height, w.width, CV_8U, cv::Scalar(255));
  cv::Mat band(w.height, w.width, CV_32F);
  cv::Mat m(w.height, w.width, CV_8U);
  for (size_t i = 0; i < bands_.size(); ++i) {
    GDALRasterBand* rb = ds_->GetRasterBand(bands_[i]);
    if (rb->RasterIO(GF_Read, w.x0, w.y0, w.width, w.height, band.data, w.width, w.height,
                     GDT_Float32, 0, 0) != CE_None) {
      return common::DataLoss("cannot read pixels (" + std::to_string(w.x0) + ", " +
                              std::to_string(w.y0) + ") of band " + std::to_string(bands_[i]) +
                              " of " + what_ + ": " + LastGdalError() +
                              " (the file may be truncated or corrupt)");
    }
    GDALRasterBand* mb = rb->GetMaskBand();
    if (mb && (rb->GetMaskFlags() & GMF_ALL_VALID) == 0) {
      if (mb->RasterIO(GF_Read, w.x0, w.y0, w.width, w.height, m.data, w.width, w.height, GDT_Byte,
                       0, 0) != CE_None) {
        return common::DataLoss("cannot read the mask of band " + std::to_string(bands_[i]) +
                                " of " + what_ + ": " + LastGdalError());
      }
      cv::Mat valid = m > 0;
      cv::bitwise_and(*mask, valid, *mask);
    }
    const Stretch& st = stretch_[i];
    if (st.offset != 0 || st.scale != 1) band = (band - st.offset) * st.scale;
    cv::min(cv::max(band, 0.0), 255.0, band);
    acc += band * weights_[i];
  }
  acc.convertTo(*grey, CV_8U);
  // Keypoints need a neighbourhood of valid pixels: erode the mask so that none is placed
  // against a nodata edge, where the descriptor would describe the fill value.
  if (cv::countNonZero(*mask) != mask->rows * mask->cols) {
    cv::erode(*mask, *mask, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(17, 17)));
  }
  return common::OkStatus();
}

}  // namespace navmark::geodata
