#include "cli/commands.h"

#include <cstdio>
#include <map>

#include "common/log.h"

namespace navmark::cli {

CLI::Transformer LuminanceBand() {
  return CLI::Transformer(std::map<std::string, std::string>{{"luminance", "-1"}},
                          CLI::ignore_case);
}

int Fail(const std::string& message) {
  std::fprintf(stderr, "error: %s\n", message.c_str());
  return 1;
}

common::Status Failure(std::string message) { return common::InvalidArgument(std::move(message)); }

int Report(const common::Status& status) { return status.ok() ? 0 : Fail(status.message()); }

Action Command(std::function<common::Status()> run) {
  return [run = std::move(run)] { return Report(run()); };
}

std::string Thousands(int64_t v) {
  std::string s = std::to_string(v);
  for (int i = static_cast<int>(s.size()) - 3; i > (v < 0 ? 1 : 0); i -= 3) s.insert(i, ",");
  return s;
}

namespace {

// The first word that is not an option (or an option's value): the command asked for.
std::string CommandWord(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--home") {
      ++i;
      continue;
    }
    if (!a.empty() && a[0] != '-') return a;
  }
  return "";
}

}  // namespace

int Run(CLI::App& app, GlobalFlags& g, Action& action, int argc, char** argv) {
  app.add_flag("-v,--verbose", g.verbose, "log what happens (structured lines on stderr)");
  // An unknown command is an error even with --help, so that scripts can tell.
  if (const std::string word = CommandWord(argc, argv); !word.empty()) {
    std::string known;
    bool found = false;
    for (const CLI::App* sub : app.get_subcommands({})) {
      found |= sub->get_name() == word;
      known += (known.empty() ? "" : ", ") + sub->get_name();
    }
    if (!found) {
      return Fail("'" + word + "' is not a command of " + app.get_name() +
                  " (its commands: " + known + "); run " + app.get_name() + " --help");
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  if (g.verbose) common::log::SetLevel(common::log::Level::kInfo);
  return action ? action() : 0;
}

}  // namespace navmark::cli
