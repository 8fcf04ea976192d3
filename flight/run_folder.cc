#include "flight/run_folder.h"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "common/atomic_file.h"
#include "common/number_text.h"
#include "flight/json_int.h"

namespace navmark::flight {
namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

// A CSV table with a header; cells looked up by column name.
class Table {
 public:
  static common::StatusOr<Table> Read(const fs::path& path, const std::vector<std::string>& need) {
    std::ifstream in(path);
    if (!in) return common::NotFound("cannot read '" + path.string() + "'");
    Table t;
    t.path_ = path.string();
    std::string line;
    if (!std::getline(in, line)) return common::DataLoss("'" + t.path_ + "' is empty");
    auto header = Split(line);
    for (size_t i = 0; i < header.size(); ++i) t.col_[header[i]] = i;
    for (const auto& n : need) {
      if (!t.col_.count(n)) return common::DataLoss("'" + t.path_ + "' has no column '" + n + "'");
    }
    while (std::getline(in, line)) {
      if (line.empty()) continue;
      auto cells = Split(line);
      if (cells.size() != header.size()) {
        return common::DataLoss("'" + t.path_ + "' line " + std::to_string(t.rows_.size() + 2) +
                                " has " + std::to_string(cells.size()) + " cells, the header " +
                                std::to_string(header.size()));
      }
      t.rows_.push_back(std::move(cells));
    }
    return t;
  }
  size_t rows() const { return rows_.size(); }
  bool Has(const std::string& c) const { return col_.count(c) != 0; }
  const std::string& Text(size_t r, const std::string& c) const { return rows_[r][col_.at(c)]; }
  common::StatusOr<double> Number(size_t r, const std::string& c) const {
    const std::string& s = Text(r, c);
    char* end = nullptr;
    const double v = std::strtod(s.c_str(), &end);
    if (s.empty() || *end != '\0') {
      return common::DataLoss("'" + path_ + "' line " + std::to_string(r + 2) + ": " + c + " '" +
                              s + "' is not a number");
    }
    return v;
  }
  // A count or frame number: a whole number of at most 2^53 in magnitude. Converting any
  // other double to int64_t (1e300, NaN) would be undefined behaviour.
  common::StatusOr<int64_t> WholeNumber(size_t r, const std::string& c) const {
    NAVMARK_ASSIGN_OR_RETURN(const double v, Number(r, c));
    if (!(v == std::floor(v) && std::abs(v) <= 9007199254740992.0)) {
      return common::DataLoss("'" + path_ + "' line " + std::to_string(r + 2) + ": " + c + " '" +
                              Text(r, c) + "' is not a whole number within +-2^53");
    }
    return static_cast<int64_t>(v);
  }

 private:
  static std::vector<std::string> Split(const std::string& line) {
    std::vector<std::string> out;
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) {
      if (!c.empty() && c.back() == '\r') c.pop_back();
      out.push_back(c);
    }
    if (!line.empty() && line.back() == ',') out.emplace_back();
    return out;
  }
  std::string path_;
  std::map<std::string, size_t> col_;
  std::vector<std::vector<std::string>> rows_;
};

std::string N(double v) { return common::ExactText(v); }

}  // namespace

std::string FixesCsvHeader() {
  return "frame,time_s,status,reason,mode,lat_deg,lon_deg,height_m,roll_deg,pitch_deg,yaw_deg,"
         "var_n_m2,var_e_m2,var_d_m2,inliers,candidates,extract_ms,match_ms,ransac_ms,refine_ms,"
         "sigma_roll_deg,sigma_pitch_deg,sigma_yaw_deg,rms_px,noise_scale,map_sigma_m,passes\n";
}

std::string CsvLine(const FixRow& f) {
  std::string reason = f.reason;
  for (char& c : reason) c = (c == ',' || c == '\n') ? ';' : c;
  return std::to_string(f.frame) + "," + N(f.time_s) + "," + f.status + "," + reason + "," +
         f.mode + "," + N(f.lat_deg) + "," + N(f.lon_deg) + "," + N(f.height_m) + "," +
         N(f.roll_deg) + "," + N(f.pitch_deg) + "," + N(f.yaw_deg) + "," + N(f.var_n_m2) + "," +
         N(f.var_e_m2) + "," + N(f.var_d_m2) + "," + std::to_string(f.inliers) + "," +
         std::to_string(f.candidates) + "," + N(f.extract_ms) + "," + N(f.match_ms) + "," +
         N(f.ransac_ms) + "," + N(f.refine_ms) + "," + N(f.sigma_roll_deg) + "," +
         N(f.sigma_pitch_deg) + "," + N(f.sigma_yaw_deg) + "," + N(f.rms_px) + "," +
         N(f.noise_scale) + "," + N(f.map_sigma_m) + "," + std::to_string(f.passes) + "\n";
}

std::string NavCsvHeader() {
  return "frame,time_s,lat_deg,lon_deg,height_m,var_n_m2,var_e_m2,var_d_m2,cov_ne_m2,"
         "vel_err_n_mps,vel_err_e_mps,sigma_vel_n_mps,sigma_vel_e_mps,att_err_roll_deg,"
         "att_err_pitch_deg,att_err_yaw_deg,sigma_att_roll_deg,sigma_att_pitch_deg,"
         "sigma_att_yaw_deg,map_err_n_m,map_err_e_m,sigma_map_n_m,sigma_map_e_m,map_off_p,fix,"
         "fix_d2,reason\n";
}

std::string CsvLine(const NavRow& r) {
  std::string reason = r.reason;
  for (char& c : reason) c = (c == ',' || c == '\n') ? ';' : c;
  return std::to_string(r.frame) + "," + N(r.time_s) + "," + N(r.lat_deg) + "," + N(r.lon_deg) +
         "," + N(r.height_m) + "," + N(r.var_n_m2) + "," + N(r.var_e_m2) + "," + N(r.var_d_m2) +
         "," + N(r.cov_ne_m2) + "," + N(r.vel_err_n_mps) + "," + N(r.vel_err_e_mps) + "," +
         N(r.sigma_vel_n_mps) + "," + N(r.sigma_vel_e_mps) + "," + N(r.att_err_roll_deg) + "," +
         N(r.att_err_pitch_deg) + "," + N(r.att_err_yaw_deg) + "," + N(r.sigma_att_roll_deg) + "," +
         N(r.sigma_att_pitch_deg) + "," + N(r.sigma_att_yaw_deg) + "," + N(r.map_err_n_m) + "," +
         N(r.map_err_e_m) + "," + N(r.sigma_map_n_m) + "," + N(r.sigma_map_e_m) + "," +
         N(r.map_off_p) + "," + r.fix + "," + N(r.fix_d2) + "," + reason + "\n";
}

std::string SearchCsvHeader() {
  return "frame,time_s,peak_min_lat_deg,peak_min_lon_deg,peak_max_lat_deg,peak_max_lon_deg,"
         "peak_mass,confident,likelihood_ms,event,check_ms,check_inliers\n";
}

std::string CsvLine(const SearchRow& r) {
  return std::to_string(r.frame) + "," + N(r.time_s) + "," + N(r.peak_min_lat_deg) + "," +
         N(r.peak_min_lon_deg) + "," + N(r.peak_max_lat_deg) + "," + N(r.peak_max_lon_deg) + "," +
         N(r.peak_mass) + "," + (r.confident ? "1" : "0") + "," + N(r.likelihood_ms) + "," +
         r.event + "," + N(r.check_ms) + "," + std::to_string(r.check_inliers) + "\n";
}

namespace {

common::Status WriteRunJson(const std::string& dir, const std::string& label,
                            const std::string& settings_json) {
  json j = {{"format", "navmark-run"},
            {"format_version", kRunFormatVersion},
            {"label", label},
            {"settings", json::parse(settings_json)}};
  return common::WriteFileAtomically(fs::path(dir) / "run.json", j.dump(2) + "\n");
}

common::Status WritePosterior(const std::string& dir, const std::vector<PosteriorCell>& cells) {
  std::string p = "min_lat_deg,min_lon_deg,max_lat_deg,max_lon_deg,mass\n";
  for (const PosteriorCell& c : cells) {
    p += N(c.min_lat_deg) + "," + N(c.min_lon_deg) + "," + N(c.max_lat_deg) + "," +
         N(c.max_lon_deg) + "," + N(c.mass) + "\n";
  }
  return common::WriteFileAtomically(fs::path(dir) / "posterior_sum.csv", p);
}

template <typename Row>
std::string Table(const std::string& header, const std::vector<Row>& rows) {
  std::string s = header;
  for (const Row& r : rows) s += CsvLine(r);
  return s;
}

}  // namespace

common::Status WriteRun(const std::string& dir, const RunOutput& run) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return common::Internal("cannot create '" + dir + "': " + ec.message());
  NAVMARK_RETURN_IF_ERROR(WriteRunJson(dir, run.label, run.settings_json));
  if (run.has_fixes) {
    NAVMARK_RETURN_IF_ERROR(common::WriteFileAtomically(fs::path(dir) / "fixes.csv",
                                                        Table(FixesCsvHeader(), run.fixes)));
  }
  if (run.has_nav) {
    NAVMARK_RETURN_IF_ERROR(
        common::WriteFileAtomically(fs::path(dir) / "nav.csv", Table(NavCsvHeader(), run.nav)));
  }
  if (run.has_search) {
    NAVMARK_RETURN_IF_ERROR(common::WriteFileAtomically(fs::path(dir) / "search.csv",
                                                        Table(SearchCsvHeader(), run.search)));
    NAVMARK_RETURN_IF_ERROR(WritePosterior(dir, run.posterior));
  }
  return common::OkStatus();
}

// ---- RunStream: the same files, a row at a time.

RunStream::~RunStream() {
  for (FILE* f : {fixes_, nav_, search_}) {
    if (f) std::fclose(f);
  }
}

common::StatusOr<std::unique_ptr<RunStream>> RunStream::Open(const std::string& dir,
                                                             bool with_search) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return common::Internal("cannot create '" + dir + "': " + ec.message());
  std::unique_ptr<RunStream> s(new RunStream());
  s->dir_ = dir;
  auto open = [&](const char* name, const std::string& header, FILE** out) -> common::Status {
    const std::string path = (fs::path(dir) / name).string();
    *out = std::fopen(path.c_str(), "w");
    if (!*out) return common::Internal("cannot write '" + path + "': " + std::strerror(errno));
    if (std::fputs(header.c_str(), *out) < 0 || std::fflush(*out) != 0) {
      return common::Internal("cannot write '" + path + "': " + std::strerror(errno));
    }
    return common::OkStatus();
  };
  NAVMARK_RETURN_IF_ERROR(open("fixes.csv", FixesCsvHeader(), &s->fixes_));
  NAVMARK_RETURN_IF_ERROR(open("nav.csv", NavCsvHeader(), &s->nav_));
  if (with_search) NAVMARK_RETURN_IF_ERROR(open("search.csv", SearchCsvHeader(), &s->search_));
  return s;
}

common::Status RunStream::Append(FILE* f, const char* name, const std::string& line) {
  if (!f) return common::FailedPrecondition(std::string("this run has no ") + name);
  if (std::fputs(line.c_str(), f) < 0 || std::fflush(f) != 0) {
    return common::Internal("cannot write '" + (fs::path(dir_) / name).string() +
                            "': " + std::strerror(errno));
  }
  return common::OkStatus();
}

common::Status RunStream::Add(const FixRow& r) { return Append(fixes_, "fixes.csv", CsvLine(r)); }
common::Status RunStream::Add(const NavRow& r) { return Append(nav_, "nav.csv", CsvLine(r)); }
common::Status RunStream::Add(const SearchRow& r) {
  return Append(search_, "search.csv", CsvLine(r));
}

common::Status RunStream::Finish(const std::string& label, const std::string& settings_json,
                                 const std::vector<PosteriorCell>* posterior) {
  if (posterior) NAVMARK_RETURN_IF_ERROR(WritePosterior(dir_, *posterior));
  return WriteRunJson(dir_, label, settings_json);
}

namespace {

// run.json: the label and settings (optional: older runs have none).
common::Status ReadRunJson(const fs::path& jpath, const std::string& dir, RunOutput* run) {
  std::ifstream in(jpath);
  try {
    json j = json::parse(in);
    if (j.value("format", "") != "navmark-run") {
      return common::InvalidArgument("'" + jpath.string() + "' is not a NavMark run description");
    }
    if (j.contains("format_version") && IntAt(j, "format_version") > kRunFormatVersion) {
      return common::FailedPrecondition("run '" + dir + "' is of a newer format: upgrade NavMark");
    }
    if (!j.value("label", "").empty()) run->label = j["label"];
    run->settings_json = j.value("settings", json::object()).dump();
  } catch (const json::exception& e) {
    return common::InvalidArgument("'" + jpath.string() + "' is damaged: " + e.what());
  }
  return common::OkStatus();
}

common::Status ReadFixes(const fs::path& fixes, RunOutput* run) {
  NAVMARK_ASSIGN_OR_RETURN(
      auto t,
      Table::Read(fixes, {"frame",      "time_s",     "status",   "reason",    "mode",
                          "lat_deg",    "lon_deg",    "height_m", "roll_deg",  "pitch_deg",
                          "yaw_deg",    "var_n_m2",   "var_e_m2", "var_d_m2",  "inliers",
                          "candidates", "extract_ms", "match_ms", "ransac_ms", "refine_ms"}));
  run->has_fixes = true;
  for (size_t r = 0; r < t.rows(); ++r) {
    FixRow f;
    NAVMARK_ASSIGN_OR_RETURN(f.frame, t.WholeNumber(r, "frame"));
    NAVMARK_ASSIGN_OR_RETURN(f.time_s, t.Number(r, "time_s"));
    f.status = t.Text(r, "status");
    f.reason = t.Text(r, "reason");
    f.mode = t.Text(r, "mode");
    if (f.status != "fix" && f.status != "refused") {
      return common::DataLoss("'" + fixes.string() + "' line " + std::to_string(r + 2) +
                              ": status must be fix or refused, not '" + f.status + "'");
    }
    std::pair<const char*, double*> nums[] = {
        {"lat_deg", &f.lat_deg},       {"lon_deg", &f.lon_deg},     {"height_m", &f.height_m},
        {"roll_deg", &f.roll_deg},     {"pitch_deg", &f.pitch_deg}, {"yaw_deg", &f.yaw_deg},
        {"var_n_m2", &f.var_n_m2},     {"var_e_m2", &f.var_e_m2},   {"var_d_m2", &f.var_d_m2},
        {"extract_ms", &f.extract_ms}, {"match_ms", &f.match_ms},   {"ransac_ms", &f.ransac_ms},
        {"refine_ms", &f.refine_ms}};
    for (auto& [name, ptr] : nums) {
      NAVMARK_ASSIGN_OR_RETURN(*ptr, t.Number(r, name));
    }
    NAVMARK_ASSIGN_OR_RETURN(f.inliers, t.WholeNumber(r, "inliers"));
    NAVMARK_ASSIGN_OR_RETURN(f.candidates, t.WholeNumber(r, "candidates"));
    // Added with the estimated attitude, the residuals and the map's sigma after it: older
    // runs lack them.
    std::pair<const char*, double*> sigmas[] = {
        {"sigma_roll_deg", &f.sigma_roll_deg}, {"sigma_pitch_deg", &f.sigma_pitch_deg},
        {"sigma_yaw_deg", &f.sigma_yaw_deg},   {"rms_px", &f.rms_px},
        {"noise_scale", &f.noise_scale},       {"map_sigma_m", &f.map_sigma_m}};
    for (auto& [name, ptr] : sigmas) {
      if (!t.Has(name)) continue;
      NAVMARK_ASSIGN_OR_RETURN(*ptr, t.Number(r, name));
    }
    if (t.Has("passes")) {
      NAVMARK_ASSIGN_OR_RETURN(f.passes, t.WholeNumber(r, "passes"));
    }
    run->fixes.push_back(std::move(f));
  }
  return common::OkStatus();
}

common::Status ReadNav(const fs::path& nav, RunOutput* run) {
  NAVMARK_ASSIGN_OR_RETURN(auto t, Table::Read(nav, {"frame",
                                                     "time_s",
                                                     "lat_deg",
                                                     "lon_deg",
                                                     "height_m",
                                                     "var_n_m2",
                                                     "var_e_m2",
                                                     "var_d_m2",
                                                     "cov_ne_m2",
                                                     "vel_err_n_mps",
                                                     "vel_err_e_mps",
                                                     "sigma_vel_n_mps",
                                                     "sigma_vel_e_mps",
                                                     "att_err_roll_deg",
                                                     "att_err_pitch_deg",
                                                     "att_err_yaw_deg",
                                                     "sigma_att_roll_deg",
                                                     "sigma_att_pitch_deg",
                                                     "sigma_att_yaw_deg",
                                                     "fix",
                                                     "fix_d2",
                                                     "reason"}));
  run->has_nav = true;
  for (size_t r = 0; r < t.rows(); ++r) {
    NavRow n;
    NAVMARK_ASSIGN_OR_RETURN(n.frame, t.WholeNumber(r, "frame"));
    std::pair<const char*, double*> nums[] = {{"time_s", &n.time_s},
                                              {"lat_deg", &n.lat_deg},
                                              {"lon_deg", &n.lon_deg},
                                              {"height_m", &n.height_m},
                                              {"var_n_m2", &n.var_n_m2},
                                              {"var_e_m2", &n.var_e_m2},
                                              {"var_d_m2", &n.var_d_m2},
                                              {"cov_ne_m2", &n.cov_ne_m2},
                                              {"vel_err_n_mps", &n.vel_err_n_mps},
                                              {"vel_err_e_mps", &n.vel_err_e_mps},
                                              {"sigma_vel_n_mps", &n.sigma_vel_n_mps},
                                              {"sigma_vel_e_mps", &n.sigma_vel_e_mps},
                                              {"att_err_roll_deg", &n.att_err_roll_deg},
                                              {"att_err_pitch_deg", &n.att_err_pitch_deg},
                                              {"att_err_yaw_deg", &n.att_err_yaw_deg},
                                              {"sigma_att_roll_deg", &n.sigma_att_roll_deg},
                                              {"sigma_att_pitch_deg", &n.sigma_att_pitch_deg},
                                              {"sigma_att_yaw_deg", &n.sigma_att_yaw_deg},
                                              {"fix_d2", &n.fix_d2}};
    for (auto& [name, ptr] : nums) {
      NAVMARK_ASSIGN_OR_RETURN(*ptr, t.Number(r, name));
    }
    // Added with the map's hypotheses: older runs lack them.
    std::pair<const char*, double*> map[] = {{"map_err_n_m", &n.map_err_n_m},
                                             {"map_err_e_m", &n.map_err_e_m},
                                             {"sigma_map_n_m", &n.sigma_map_n_m},
                                             {"sigma_map_e_m", &n.sigma_map_e_m},
                                             {"map_off_p", &n.map_off_p}};
    for (auto& [name, ptr] : map) {
      if (!t.Has(name)) continue;
      NAVMARK_ASSIGN_OR_RETURN(*ptr, t.Number(r, name));
    }
    n.fix = t.Text(r, "fix");
    n.reason = t.Text(r, "reason");
    run->nav.push_back(n);
  }
  return common::OkStatus();
}

common::Status ReadSearch(const fs::path& search, RunOutput* run) {
  NAVMARK_ASSIGN_OR_RETURN(
      auto t, Table::Read(search, {"frame", "time_s", "peak_min_lat_deg", "peak_min_lon_deg",
                                   "peak_max_lat_deg", "peak_max_lon_deg", "peak_mass", "confident",
                                   "likelihood_ms"}));
  run->has_search = true;
  for (size_t r = 0; r < t.rows(); ++r) {
    SearchRow s;
    NAVMARK_ASSIGN_OR_RETURN(s.frame, t.WholeNumber(r, "frame"));
    std::pair<const char*, double*> nums[] = {{"time_s", &s.time_s},
                                              {"peak_min_lat_deg", &s.peak_min_lat_deg},
                                              {"peak_min_lon_deg", &s.peak_min_lon_deg},
                                              {"peak_max_lat_deg", &s.peak_max_lat_deg},
                                              {"peak_max_lon_deg", &s.peak_max_lon_deg},
                                              {"peak_mass", &s.peak_mass},
                                              {"likelihood_ms", &s.likelihood_ms}};
    for (auto& [name, ptr] : nums) {
      NAVMARK_ASSIGN_OR_RETURN(*ptr, t.Number(r, name));
    }
    NAVMARK_ASSIGN_OR_RETURN(const double conf, t.Number(r, "confident"));
    s.confident = conf != 0;
    // Added later: a run folder written before them reads as it was.
    if (t.Has("event")) s.event = t.Text(r, "event");
    if (t.Has("check_ms")) {
      NAVMARK_ASSIGN_OR_RETURN(s.check_ms, t.Number(r, "check_ms"));
    }
    if (t.Has("check_inliers")) {
      NAVMARK_ASSIGN_OR_RETURN(s.check_inliers, t.WholeNumber(r, "check_inliers"));
    }
    run->search.push_back(s);
  }
  return common::OkStatus();
}

common::Status ReadPosterior(const fs::path& post, RunOutput* run) {
  NAVMARK_ASSIGN_OR_RETURN(auto p, Table::Read(post, {"min_lat_deg", "min_lon_deg", "max_lat_deg",
                                                      "max_lon_deg", "mass"}));
  for (size_t r = 0; r < p.rows(); ++r) {
    PosteriorCell c;
    std::pair<const char*, double*> nums[] = {{"min_lat_deg", &c.min_lat_deg},
                                              {"min_lon_deg", &c.min_lon_deg},
                                              {"max_lat_deg", &c.max_lat_deg},
                                              {"max_lon_deg", &c.max_lon_deg},
                                              {"mass", &c.mass}};
    for (auto& [name, ptr] : nums) {
      NAVMARK_ASSIGN_OR_RETURN(*ptr, p.Number(r, name));
    }
    run->posterior.push_back(c);
  }
  return common::OkStatus();
}

}  // namespace

common::StatusOr<RunOutput> ReadRun(const std::string& dir) {
  RunOutput run;
  run.dir = dir;
  run.label = fs::path(dir).filename().string();
  if (!fs::is_directory(dir)) return common::NotFound("run folder '" + dir + "' does not exist");
  const fs::path jpath = fs::path(dir) / "run.json";
  if (fs::exists(jpath)) NAVMARK_RETURN_IF_ERROR(ReadRunJson(jpath, dir, &run));
  const fs::path fixes = fs::path(dir) / "fixes.csv";
  if (fs::exists(fixes)) NAVMARK_RETURN_IF_ERROR(ReadFixes(fixes, &run));
  const fs::path nav = fs::path(dir) / "nav.csv";
  if (fs::exists(nav)) NAVMARK_RETURN_IF_ERROR(ReadNav(nav, &run));
  const fs::path search = fs::path(dir) / "search.csv";
  if (fs::exists(search)) {
    NAVMARK_RETURN_IF_ERROR(ReadSearch(search, &run));
    const fs::path post = fs::path(dir) / "posterior_sum.csv";
    if (fs::exists(post)) NAVMARK_RETURN_IF_ERROR(ReadPosterior(post, &run));
  }
  if (!run.has_fixes && !run.has_search) {
    return common::NotFound(
        "run folder '" + dir +
        "' has neither fixes.csv nor search.csv (is it a `navmark locate` output?)");
  }
  return run;
}

}  // namespace navmark::flight
