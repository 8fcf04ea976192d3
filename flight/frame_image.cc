#include "flight/frame_image.h"

#include <png.h>

#include <cstring>
#include <filesystem>
#include <opencv2/imgproc.hpp>

namespace navmark::flight {

common::StatusOr<cv::Mat> ReadFrameGrey(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    return common::NotFound("frame '" + path + "' does not exist");
  }
  png_image image;
  std::memset(&image, 0, sizeof(image));
  image.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&image, path.c_str())) {
    const std::string why = image.message;
    png_image_free(&image);
    return common::InvalidArgument("frame '" + path + "' is not a readable PNG (" + why +
                                   "): flight folders hold PNG frames");
  }
  const bool colour = (image.format & PNG_FORMAT_FLAG_COLOR) != 0;
  // 8 bits per channel, no alpha: as OpenCV decodes it before its own grey conversion.
  image.format = colour ? PNG_FORMAT_RGB : PNG_FORMAT_GRAY;
  cv::Mat pixels(int(image.height), int(image.width), colour ? CV_8UC3 : CV_8UC1);
  if (!png_image_finish_read(&image, nullptr, pixels.data, int(pixels.step[0]), nullptr)) {
    const std::string why = image.message;
    png_image_free(&image);
    return common::InvalidArgument("frame '" + path + "' could not be decoded: " + why);
  }
  if (!colour) return pixels;
  cv::Mat grey;
  cv::cvtColor(pixels, grey, cv::COLOR_RGB2GRAY);
  return grey;
}

common::Status WriteFrameGrey(const std::string& path, const cv::Mat& grey) {
  if (grey.type() != CV_8UC1 || grey.empty()) {
    return common::InvalidArgument("a frame to write must be 8-bit grey");
  }
  png_image image;
  std::memset(&image, 0, sizeof image);
  image.version = PNG_IMAGE_VERSION;
  image.width = png_uint_32(grey.cols);
  image.height = png_uint_32(grey.rows);
  image.format = PNG_FORMAT_GRAY;
  if (!png_image_write_to_file(&image, path.c_str(), 0, grey.data, png_int_32(grey.step[0]),
                               nullptr)) {
    const std::string why = image.message;
    png_image_free(&image);
    return common::Unavailable("cannot write the frame '" + path + "': " + why);
  }
  return common::OkStatus();
}

}  // namespace navmark::flight
