// Reading (and, for a camera's grabber, writing) a flight folder's camera frames (PNG) as the 8-bit
// grey images navigation takes, with libpng alone: the aircraft build does not link OpenCV's image
// codecs, which on Debian bring GDAL (and with it libpq and PROJ) along.
#pragma once

#include <opencv2/core.hpp>
#include <string>

#include "common/status.h"

namespace navmark::flight {

// The frame at `path` as CV_8UC1, as cv::imread(path, IMREAD_GRAYSCALE) gives it: grey PNGs
// as stored (16-bit ones scaled to 8), colour ones through OpenCV's RGB -> grey weights.
// NOT_FOUND for a missing file; INVALID_ARGUMENT for a file that is not a readable PNG.
common::StatusOr<cv::Mat> ReadFrameGrey(const std::string& path);

// Writes an 8-bit grey frame (CV_8UC1) as a PNG at `path` (as it is: the caller renames it into
// place). INVALID_ARGUMENT for another type; UNAVAILABLE when the file cannot be written.
common::Status WriteFrameGrey(const std::string& path, const cv::Mat& grey);

}  // namespace navmark::flight
