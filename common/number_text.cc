#include "common/number_text.h"

#include <cstdio>

namespace navmark::common {

std::string ExactText(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

}  // namespace navmark::common
