// navmark eval FLIGHT --run RUN [--run RUN2 ...]   (placeholder until eval/ lands)
#include "cli/commands.h"
namespace navmark::cli {
void RegisterEval(CLI::App&, GlobalFlags&, Action&) {}
}  // namespace navmark::cli
