// Small helpers shared by the GDAL-facing ingest code.
#pragma once

#include <cpl_error.h>

#include <string>

namespace navmark::geodata {

// Silences GDAL's stderr printing for a scope; errors are read with LastGdalError().
class QuietGdalErrors {
 public:
  QuietGdalErrors() {
    CPLPushErrorHandler(CPLQuietErrorHandler);
    CPLErrorReset();
  }
  ~QuietGdalErrors() { CPLPopErrorHandler(); }
  QuietGdalErrors(const QuietGdalErrors&) = delete;
  QuietGdalErrors& operator=(const QuietGdalErrors&) = delete;
};

inline std::string LastGdalError() {
  const char* m = CPLGetLastErrorMsg();
  return (m && *m) ? std::string(m) : std::string("no further detail from GDAL");
}

}  // namespace navmark::geodata
