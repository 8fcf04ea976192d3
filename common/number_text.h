// Doubles as text that parses back to the same double (SQL parameters, WKT): %.17g.
#pragma once

#include <string>

namespace navmark::common {

std::string ExactText(double v);

}  // namespace navmark::common
