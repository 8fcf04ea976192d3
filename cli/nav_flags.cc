#include "cli/nav_flags.h"

#include <nlohmann/json.hpp>

#include "common/geodesy.h"

namespace navmark::cli {

void AddNavFlags(CLI::App* cmd, NavFlags& f) {
  cmd->add_flag("--search", f.search,
                "wide-area search first (ch. IV): track only once its peak is confident; over "
                "keypoints (brisk|orb|akaze: 2-NN votes) or templates (the rectified frame "
                "correlated with a map of the cached templates)");
  cmd->add_option("--search-k", f.search_k, "landmarks in the search's reference set (k)")
      ->capture_default_str();
  cmd->add_option("--search-f", f.search_f, "query keypoints per frame for the search (f)")
      ->capture_default_str();
  cmd->add_option("--search-index", f.search_index,
                  "2-NN search of the wide-area search: ivf (inverted file) or exact")
      ->check(CLI::IsMember({"ivf", "exact"}))
      ->capture_default_str();
  cmd->add_option("--search-nprobe", f.search_nprobe, "lists the ivf index probes per query")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_flag("--no-search-check", f.no_search_check,
                "hand over on the posterior alone (no geometric check of the top cells)");
  cmd->add_option("--ins-velocity-sigma", f.ins_velocity_sigma,
                  "the INS's velocity error at the start, m/s (navigation solution; default: "
                  "flight.json's INS model, else 0.05)");
  cmd->add_option("--ins-accel-bias", f.ins_accel_bias,
                  "the INS's residual accelerometer bias, m/s^2 (default: flight.json, else 5e-4)");
  cmd->add_option("--ins-vrw", f.ins_vrw,
                  "the INS's velocity random walk, m/s/sqrt(s) (default: flight.json, else 0.01)");
  cmd->add_option("--ins-baro-bias", f.ins_baro_bias,
                  "the height's constant error, m (default: flight.json, else 10)");
  cmd->add_option("--ins-baro-sigma", f.ins_baro_sigma,
                  "the height's Gauss-Markov error, m (default: flight.json, else 3)");
  cmd->add_option("--ins-baro-tau", f.ins_baro_tau,
                  "its correlation time, s (default: flight.json, else 300)");
  cmd->add_option("--ins-attitude-sigma", f.ins_attitude_sigma,
                  "the INS attitude error per axis, degrees (default: flight.json, else 0.1)");
  cmd->add_option("--ins-attitude-tau", f.ins_attitude_tau,
                  "its correlation time, s (default: flight.json, else 60)");
  cmd->add_option("--map-sigma", f.map_sigma,
                  "the map's error under the footprint, m per horizontal axis: an offset its "
                  "landmarks share, in each fix's covariance, and a state of the navigation "
                  "solution (how far consecutive fixes share an error)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1000.0));
  cmd->add_option("--map-tau", f.map_tau,
                  "how long that error stays, s (about the footprint's length over the speed)")
      ->capture_default_str()
      ->check(CLI::Range(0.001, 1e6));
  cmd->add_option("--map-bias-sigma", f.map_bias_sigma,
                  "the part of the map's error that does not wander, m per horizontal axis (one "
                  "year's registration against another: in the solution's sigma, never told "
                  "from the INS's own error)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1000.0));
  cmd->add_option("--map-error", f.map_error,
                  "adapt: the solution weighs a good map (--good-map-sigma) against one off by "
                  "--map-sigma by how well each foresees the fixes, and follows the likelier "
                  "(nav.csv map_off_p); estimate: it assumes the map off and estimates the error "
                  "from how the fixes wander against the INS; consider: it only carries that "
                  "error in its sigma (docs/aircraft.md)")
      ->capture_default_str()
      ->check(CLI::IsMember({"adapt", "estimate", "consider"}));
  cmd->add_option("--good-map-sigma", f.good_map_sigma,
                  "adapt's good map: its error per horizontal axis, m (about a template's "
                  "localisation)")
      ->capture_default_str()
      ->check(CLI::Range(0.001, 1000.0));
}

std::pair<client::fusion::InsErrorSpec, std::string> InsSpecFor(const NavFlags& f,
                                                                const std::string& settings) {
  client::fusion::InsErrorSpec s;
  std::string from = "defaults (tactical grade)";
  const nlohmann::json j = nlohmann::json::parse(settings, nullptr, false);
  if (j.is_object() && j.contains("ins") && j["ins"].is_object()) {
    const auto& ins = j["ins"];
    auto take = [&](const char* key, double* v) {
      if (ins.contains(key) && ins[key].is_number()) *v = ins[key].get<double>();
    };
    take("initial_velocity_sigma_mps", &s.velocity_sigma_mps);
    take("accel_bias_sigma_mps2", &s.accel_bias_sigma_mps2);
    take("velocity_random_walk_mps_per_sqrt_s", &s.velocity_random_walk);
    take("baro_bias_sigma_m", &s.baro_bias_sigma_m);
    take("baro_sigma_m", &s.baro_sigma_m);
    take("baro_tau_s", &s.baro_tau_s);
    double att_deg = -1;
    take("attitude_sigma_deg", &att_deg);
    if (att_deg >= 0) s.attitude_sigma_rad = common::DegToRad(att_deg);
    take("attitude_tau_s", &s.attitude_tau_s);
    from = "flight.json";
  }
  bool flag = false;
  auto over = [&](double v, double* dst) {
    if (v >= 0) *dst = v, flag = true;
  };
  over(f.ins_velocity_sigma, &s.velocity_sigma_mps);
  over(f.ins_accel_bias, &s.accel_bias_sigma_mps2);
  over(f.ins_vrw, &s.velocity_random_walk);
  over(f.ins_baro_bias, &s.baro_bias_sigma_m);
  over(f.ins_baro_sigma, &s.baro_sigma_m);
  over(f.ins_baro_tau, &s.baro_tau_s);
  if (f.ins_attitude_sigma >= 0) s.attitude_sigma_rad = common::DegToRad(f.ins_attitude_sigma);
  over(f.ins_attitude_tau, &s.attitude_tau_s);
  flag = flag || f.ins_attitude_sigma >= 0;
  if (flag) from += " and flags";
  return {s, from};
}

client::NavigatorOptions NavigatorOptionsFor(const TrackFlags& t, const NavFlags& f,
                                             common::DescriptorKind kind, bool search,
                                             const client::fusion::InsErrorSpec& ins_spec) {
  client::NavigatorOptions o = NavigatorOptionsFrom(t, kind);
  o.search = search;
  o.search_k = f.search_k;
  o.search_f = f.search_f;
  o.search_options.index = f.search_index == "exact" ? client::search::SearchIndex::kExact
                                                     : client::search::SearchIndex::kIvf;
  o.search_options.nprobe = f.search_nprobe;
  o.search_options.check = !f.no_search_check;
  o.fusion.ins = ins_spec;
  o.fusion.map_sigma_m = f.map_sigma;
  o.fusion.map_tau_s = f.map_tau;
  o.fusion.map_bias_sigma_m = f.map_bias_sigma;
  o.fusion.estimate_map = f.map_error != "consider";
  o.fusion.adapt_map = f.map_error == "adapt";
  o.fusion.good_map_sigma_m = f.good_map_sigma;
  return o;
}

std::string SettingsJson(const TrackFlags& t, const NavFlags& f, const std::string& flight_name,
                         const std::vector<common::TileId>& damaged,
                         const client::search::TemplateSearch* ts,
                         const client::fusion::InsErrorSpec& ins, const std::string& ins_from) {
  nlohmann::json j{{"mode", ModeOf(t)},
                   {"relief_sigma_m", t.relief_sigma},
                   {"image_noise", t.image_noise},
                   {"robust_loss", t.robust_loss},
                   {"learn_residuals", t.learn_residuals},
                   {"map_sigma_per_spread", t.map_sigma_per_spread},
                   {"rematch_attitude_deg", t.rematch_attitude},
                   {"camera", t.camera_file.empty() ? "nominal" : t.camera_file},
                   {"scale_filter", !t.no_scale_filter},
                   {"k", t.k},
                   {"j", t.j},
                   {"zoom", t.zoom},
                   {"kind", t.kind},
                   {"flight", flight_name}};
  if (f.search) j["search"] = ts ? "template" : "keypoint";
  if (t.kind == "template") j["template_channels"] = t.template_channels;
  // The navigation solution's INS error model, and where it came from.
  j["ins_spec"] = {{"velocity_sigma_mps", ins.velocity_sigma_mps},
                   {"accel_bias_sigma_mps2", ins.accel_bias_sigma_mps2},
                   {"velocity_random_walk", ins.velocity_random_walk},
                   {"baro_bias_sigma_m", ins.baro_bias_sigma_m},
                   {"baro_sigma_m", ins.baro_sigma_m},
                   {"baro_tau_s", ins.baro_tau_s},
                   {"attitude_sigma_deg", common::RadToDeg(ins.attitude_sigma_rad)},
                   {"attitude_tau_s", ins.attitude_tau_s},
                   {"from", ins_from}};
  // The map's error as the solution models it.
  j["map_error"] = {{"sigma_m", f.map_sigma},
                    {"tau_s", f.map_tau},
                    {"bias_sigma_m", f.map_bias_sigma},
                    {"mode", f.map_error}};
  if (f.map_error == "adapt") j["map_error"]["good_sigma_m"] = f.good_map_sigma;
  if (ts) {
    // The map the search correlated with, and the share of the extent it did not hold.
    j["template_search"] = {{"map_width_px", ts->map_size().width},
                            {"map_height_px", ts->map_size().height},
                            {"gsd_m", ts->gsd_m()},
                            {"memory_mb", double(ts->memory_bytes()) / 1e6},
                            {"build_ms", ts->build_ms()},
                            {"extent_km2", ts->extent_km2()},
                            {"unmapped_fraction", ts->unmapped_fraction()}};
  }
  // Only when there were any, so that a clean run's settings read as before.
  if (!damaged.empty()) {
    auto& d = j["damaged_tiles"] = nlohmann::json::array();
    for (const auto& t : damaged) d.push_back(common::ToString(t));
  }
  return j.dump();
}

}  // namespace navmark::cli
