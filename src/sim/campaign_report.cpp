// The campaign's report: campaign.json (per controller and paired against
// ssm) and report.html (self-contained: the tables and SVG figures inline).
// docs/campaigns.md says what each number is.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>

#include "dangerfield/io/text_file.hpp"
#include "dangerfield/sim/campaign.hpp"
#include "sim/campaign_detail.hpp"

namespace dangerfield::sim {

MeanCi mean_ci(const std::vector<double>& v) {
  MeanCi r;
  r.n = static_cast<long>(v.size());
  if (v.empty()) return r;
  double s = 0.0;
  for (double x : v) s += x;
  r.mean = s / static_cast<double>(v.size());
  if (v.size() < 2) return r;
  double ss = 0.0;
  for (double x : v) ss += (x - r.mean) * (x - r.mean);
  r.half = 1.96 * std::sqrt(ss / static_cast<double>(v.size() - 1) / static_cast<double>(v.size()));
  return r;
}

namespace {

namespace fs = std::filesystem;
using nlohmann::ordered_json;

ordered_json ci_json(const MeanCi& m) {
  ordered_json j;
  j["mean"] = std::isfinite(m.mean) ? ordered_json(m.mean) : ordered_json();
  j["ci95"] = std::isfinite(m.mean) ? ordered_json::array({m.mean - m.half, m.mean + m.half})
                                    : ordered_json();
  j["n"] = m.n;
  return j;
}
// The q-quantile by nearest rank of sorted values.
double quantile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return std::numeric_limits<double>::quiet_NaN();
  const auto i =
      static_cast<std::size_t>(std::clamp(std::ceil(q * static_cast<double>(sorted.size())) - 1.0,
                                          0.0, static_cast<double>(sorted.size() - 1)));
  return sorted[i];
}
ordered_json num(double v) { return std::isfinite(v) ? ordered_json(v) : ordered_json(); }
double get(const ordered_json& j, const char* key, double fallback) {
  return j.contains(key) && j[key].is_number() ? j[key].get<double>() : fallback;
}

std::string html_escape(const std::string& s) {
  std::string o;
  for (char ch : s) {
    if (ch == '<')
      o += "&lt;";
    else if (ch == '>')
      o += "&gt;";
    else if (ch == '&')
      o += "&amp;";
    else if (ch == '"')
      o += "&quot;";
    else
      o += ch;
  }
  return o;
}
std::string fmt(double v, int digits = 3) {
  if (!std::isfinite(v)) return "–";
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b;
}

const char* kColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b"};

// The histograms of the episodes' least separation, one outline per controller.
std::string separation_svg(const std::vector<std::string>& names,
                           const std::vector<std::vector<double>>& seps, double top) {
  constexpr int W = 720, H = 300, L = 60, R = 20, T = 20, B = 45, kBins = 40;
  const double bin = top / kBins;
  std::vector<std::vector<long>> counts(names.size(), std::vector<long>(kBins, 0));
  long peak = 1;
  for (std::size_t c = 0; c < names.size(); ++c)
    for (double s : seps[c]) {
      const int b = std::clamp(static_cast<int>(std::floor(std::max(s, 0.0) / bin)), 0, kBins - 1);
      peak = std::max(peak, ++counts[c][static_cast<std::size_t>(b)]);
    }
  std::string svg = "<svg xmlns='http://www.w3.org/2000/svg' width='" + std::to_string(W) +
                    "' height='" + std::to_string(H) + "' font-family='sans-serif' font-size='12'>";
  const auto x = [&](double v) { return L + (W - L - R) * v / top; };
  const auto y = [&](double v) { return H - B - (H - T - B) * v / static_cast<double>(peak); };
  svg += "<rect x='" + std::to_string(L) + "' y='" + std::to_string(T) + "' width='" +
         std::to_string(W - L - R) + "' height='" + std::to_string(H - T - B) +
         "' fill='none' stroke='#999'/>";
  for (int t = 0; t <= 4; ++t) {
    const double v = top * t / 4.0;
    svg += "<text x='" + fmt(x(v), 1) + "' y='" + std::to_string(H - B + 16) +
           "' text-anchor='middle'>" + fmt(v, 2) + "</text>";
  }
  svg += "<text x='" + std::to_string((W + L) / 2) + "' y='" + std::to_string(H - 8) +
         "' text-anchor='middle'>least separation S of the episode (m; the last bin holds the "
         "rest)</text>";
  svg += "<text x='14' y='" + std::to_string(T + (H - T - B) / 2) + "' transform='rotate(-90 14 " +
         std::to_string(T + (H - T - B) / 2) + ")' text-anchor='middle'>episodes (peak " +
         std::to_string(peak) + ")</text>";
  for (std::size_t c = 0; c < names.size(); ++c) {
    std::string path = "M" + fmt(x(0), 1) + "," + fmt(y(0), 1);
    for (int b = 0; b < kBins; ++b) {
      const double h = y(static_cast<double>(counts[c][static_cast<std::size_t>(b)]));
      path += " L" + fmt(x(b * bin), 1) + "," + fmt(h, 1) + " L" + fmt(x((b + 1) * bin), 1) + "," +
              fmt(h, 1);
    }
    path += " L" + fmt(x(top), 1) + "," + fmt(y(0), 1);
    svg +=
        "<path d='" + path + "' fill='none' stroke='" + kColours[c % 6] + "' stroke-width='1.5'/>";
    svg += "<text x='" + std::to_string(W - R - 150) + "' y='" + std::to_string(T + 16 + 15 * c) +
           "' fill='" + kColours[c % 6] + "'>" + html_escape(names[c]) + "</text>";
  }
  return svg + "</svg>";
}

// A bar per controller with its 95 % interval.
std::string bars_svg(const std::vector<std::string>& names, const std::vector<MeanCi>& v,
                     const std::string& label) {
  constexpr int W = 720, H = 260, L = 60, R = 20, T = 20, B = 55;
  double top = 0.0;
  for (const MeanCi& m : v)
    if (std::isfinite(m.mean)) top = std::max(top, m.mean + m.half);
  top = top > 0.0 ? top * 1.1 : 1.0;
  std::string svg = "<svg xmlns='http://www.w3.org/2000/svg' width='" + std::to_string(W) +
                    "' height='" + std::to_string(H) + "' font-family='sans-serif' font-size='12'>";
  const double slot =
      static_cast<double>(W - L - R) / static_cast<double>(std::max<std::size_t>(1, v.size()));
  const auto y = [&](double a) { return H - B - (H - T - B) * a / top; };
  svg += "<line x1='" + std::to_string(L) + "' y1='" + fmt(y(0), 1) + "' x2='" +
         std::to_string(W - R) + "' y2='" + fmt(y(0), 1) + "' stroke='#999'/>";
  for (std::size_t c = 0; c < v.size(); ++c) {
    if (!std::isfinite(v[c].mean)) continue;
    const double x0 = L + slot * (static_cast<double>(c) + 0.2), w = slot * 0.6;
    svg += "<rect x='" + fmt(x0, 1) + "' y='" + fmt(y(std::max(v[c].mean, 0.0)), 1) + "' width='" +
           fmt(w, 1) + "' height='" + fmt(y(0) - y(std::max(v[c].mean, 0.0)), 1) + "' fill='" +
           kColours[c % 6] + "' opacity='0.8'/>";
    const double xm = x0 + w / 2;
    svg += "<line x1='" + fmt(xm, 1) + "' y1='" + fmt(y(v[c].mean - v[c].half), 1) + "' x2='" +
           fmt(xm, 1) + "' y2='" + fmt(y(v[c].mean + v[c].half), 1) + "' stroke='black'/>";
    svg += "<text x='" + fmt(xm, 1) + "' y='" + fmt(y(std::max(v[c].mean, 0.0)) - 6, 1) +
           "' text-anchor='middle'>" + fmt(v[c].mean, 1) + "</text>";
    svg += "<text x='" + fmt(xm, 1) + "' y='" + std::to_string(H - B + 16) +
           "' text-anchor='middle'>" + html_escape(names[c]) + "</text>";
  }
  svg += "<text x='" + std::to_string((W + L) / 2) + "' y='" + std::to_string(H - 10) +
         "' text-anchor='middle'>" + html_escape(label) + " (bars: 95 % interval)</text>";
  return svg + "</svg>";
}

// The runs of a results file, by controller (in episode order) and by
// episode (for the paired differences); runs in error only counted.
struct ReportRuns {
  std::vector<std::vector<ordered_json>> by_controller;
  std::map<long, std::vector<const ordered_json*>> by_episode;
  long errors = 0;
};

ReportRuns read_report_runs(const std::string& results, const CampaignSpec& c) {
  const std::size_t nc = c.controllers.size();
  ReportRuns runs;
  runs.by_controller.resize(nc);
  int line = 0;
  for (ordered_json& j : read_json_lines(results)) {
    ++line;
    const auto it =
        std::find(c.controllers.begin(), c.controllers.end(), j.value("controller", std::string()));
    if (it == c.controllers.end())
      throw Error(results, line, "controller", "one of the campaign's");
    if (j.contains("error")) {
      ++runs.errors;
      continue;
    }
    runs.by_controller[static_cast<std::size_t>(it - c.controllers.begin())].push_back(
        std::move(j));
  }
  for (std::size_t ci = 0; ci < nc; ++ci) {
    std::sort(runs.by_controller[ci].begin(), runs.by_controller[ci].end(),
              [](const auto& a, const auto& b) {
                return a["episode"].template get<long>() < b["episode"].template get<long>();
              });
    for (const auto& j : runs.by_controller[ci]) {
      auto& v = runs.by_episode[j["episode"].get<long>()];
      v.resize(nc, nullptr);
      v[ci] = &j;
    }
  }
  return runs;
}

// A worst episode's case file. One without (it was not bad, or its results
// were moved to another machine without cases/) gets one now, if the
// campaign's files are still where it was run from and draw the same episode.
class CaseFiles {
 public:
  CaseFiles(const fs::path& dir, const CampaignSpec& c) : dir_(dir), c_(c) {}
  ordered_json operator()(const ordered_json& j, const std::string& controller) {
    const bool named = j["case"].is_string();
    if ((named && fs::exists(dir_ / j["case"].get<std::string>())) || !j.contains("x"))
      return j["case"];
    load();
    if (!campaign_) return nullptr;
    const EpisodeDraw d = draw_episode(*campaign_, j["episode"].get<long>());
    if (ordered_json(d.x) != j["x"]) return nullptr;  // another campaign now
    const std::string name = named ? fs::path(j["case"].get<std::string>()).filename().string()
                                   : case_file_name(d.episode, controller);
    fs::create_directories(dir_ / "cases");
    write_file_atomically(
        (dir_ / "cases" / name).string(),
        episode_scenario_yaml(*campaign_, baseline_, d, controller, (dir_ / "cases").string()));
    return "cases/" + name;
  }

 private:
  void load() {
    if (loaded_) return;
    loaded_ = true;
    try {
      campaign_ = load_campaign(c_.file);
      const auto b = nlohmann::json::parse(
          io::read_text_file((dir_ / "baseline.json").string(), std::size_t{1} << 20));
      baseline_.nominal_cycle_s = b.at("nominal_cycle_s").get<double>();
      baseline_.cycle_time_s = b.at("cycle_time_s").get<std::vector<double>>();
    } catch (const std::exception&) {
      campaign_.reset();
    }
  }
  fs::path dir_;
  const CampaignSpec& c_;
  std::optional<Campaign> campaign_;
  CampaignBaseline baseline_;
  bool loaded_ = false;
};

// One controller's numbers over its runs (campaign.json's entry but the
// paired differences and the worst), its least separations sorted, its
// throughput and cycle-time loss.
struct ControllerNumbers {
  ordered_json json;
  std::vector<double> separations;
  MeanCi throughput, loss;
};

ControllerNumbers controller_numbers(const std::string& controller,
                                     const std::vector<ordered_json>& r) {
  ControllerNumbers out;
  long contact = 0, standstill = 0, ssm_any = 0, stops = 0, stop_eps = 0, not_done = 0, statics = 0,
       true_contact = 0, true_any = 0, false_eps = 0, false_total = 0;
  // Mean seconds per episode in each state, and of dwell thrown away.
  const auto kStates = state_seconds(SimSummary{});  // the names, in order
  double state_sum[kStateCount] = {}, dwell_lost = 0.0, scale_sum = 0.0;
  ordered_json slowdown =
      ordered_json::object();  // s by link, first seen first (older lines: none)
  long scale_eps = 0;          // episodes with a mean speed scale (time off a dwell in RUNNING)
  long true_reason[3] = {};    // episodes with true S < S_p_true for each reason
  double ssm_total = 0.0, ssm_max = 0.0, true_total = 0.0, true_within_max = 0.0;
  std::vector<double> thr, cl;
  std::vector<double>& seps = out.separations;
  for (const auto& j : r) {
    if (get(j, "contacts_moving", 0) > 0) ++contact;
    if (get(j, "contacts_standstill", 0) > 0) ++standstill;
    const double v = get(j, "ssm_violation_s", 0);
    ssm_total += v;
    ssm_max = std::max(ssm_max, v);
    if (v > 0) ++ssm_any;
    const double s = get(j, "protective_stops", 0);
    stops += static_cast<long>(s);
    if (s > 0) ++stop_eps;
    if (!j.value("done", false)) ++not_done;
    if (get(j, "static_contacts", 0) > 0) ++statics;
    if (j["min_separation_m"].is_number()) seps.push_back(j["min_separation_m"].get<double>());
    // False stops, and where the time went (lines before them count 0).
    const double fs = get(j, "false_stops", 0);
    false_total += static_cast<long>(fs);
    if (fs > 0) ++false_eps;
    if (j.contains("state_s"))
      for (int i = 0; i < kStateCount; ++i)
        state_sum[i] += get(j["state_s"], kStates[static_cast<std::size_t>(i)].first, 0);
    dwell_lost += get(j, "dwell_lost_s", 0);
    if (j.contains("ssm_slowdown_by_link_s") && j["ssm_slowdown_by_link_s"].is_object())
      for (const auto& item : j["ssm_slowdown_by_link_s"].items())
        if (item.value().is_number())
          slowdown[item.key()] = slowdown.value(item.key(), 0.0) + item.value().get<double>();
    if (j.contains("mean_speed_scale") && j["mean_speed_scale"].is_number()) {
      scale_sum += j["mean_speed_scale"].get<double>();
      ++scale_eps;
    }
    // The truth (lines of campaigns before it have none: they count 0).
    if (get(j, "true_contacts_moving", 0) > 0) ++true_contact;
    const double tv = get(j, "true_ssm_violation_s", 0);
    true_total += tv;
    if (tv > 0) ++true_any;
    if (j.contains("true_ssm_violation_by_reason_s")) {
      const auto& why = j["true_ssm_violation_by_reason_s"];
      int k = 0;
      for (const char* reason : {"faster_than_v_h", "unseen", "within_assumptions"}) {
        if (get(why, reason, 0) > 0) ++true_reason[k];
        ++k;
      }
      true_within_max = std::max(true_within_max, get(why, "within_assumptions", 0));
    }
    thr.push_back(get(j, "throughput_cycles_per_h", 0));
    if (j["cycle_time_loss_s"].is_number()) cl.push_back(j["cycle_time_loss_s"].get<double>());
  }
  std::sort(seps.begin(), seps.end());
  out.throughput = mean_ci(thr);
  out.loss = mean_ci(cl);
  ordered_json& k = out.json;
  k["controller"] = controller;
  k["episodes"] = static_cast<long>(r.size());
  k["episodes_with_contact_moving"] = contact;
  k["episodes_with_contact_standstill"] = standstill;
  k["min_separation_m"] = {{"p0.1", num(quantile(seps, 0.001))},
                           {"p1", num(quantile(seps, 0.01))},
                           {"p50", num(quantile(seps, 0.5))},
                           {"min", num(seps.empty() ? NAN : seps.front())}};
  k["ssm_violation_s"] = {
      {"total", ssm_total},
      {"max", ssm_max},
      {"episodes_with_any", ssm_any},
      {"share_with_any",
       r.empty() ? 0.0 : static_cast<double>(ssm_any) / static_cast<double>(r.size())}};
  // SSM's truth (docs/ssm.md): the episodes that break SSM's assumptions
  // (a person faster than v_h, or first seen inside S_p) apart.
  k["true_episodes_with_contact_moving"] = true_contact;
  k["true_ssm_violation_s"] = {{"total", true_total},
                               {"episodes_with_any", true_any},
                               {"episodes_faster_than_v_h", true_reason[0]},
                               {"episodes_unseen", true_reason[1]},
                               {"episodes_within_assumptions", true_reason[2]},
                               {"max_within_assumptions", true_within_max}};
  k["protective_stops"] = {{"total", stops}, {"episodes_with_any", stop_eps}};
  // Stops and holds an oracle SSM (true people, no latency) would not have made.
  k["false_stops"] = {{"total", false_total}, {"episodes_with_any", false_eps}};
  const double n_eps = r.empty() ? 1.0 : static_cast<double>(r.size());
  ordered_json per_state;
  for (int i = 0; i < kStateCount; ++i)
    per_state[kStates[static_cast<std::size_t>(i)].first] = state_sum[i] / n_eps;
  k["state_s_per_episode"] = per_state;
  k["dwell_lost_s_per_episode"] = dwell_lost / n_eps;
  for (auto& seconds : slowdown) seconds = seconds.get<double>() / n_eps;
  k["ssm_slowdown_by_link_s_per_episode"] = slowdown;
  k["mean_speed_scale"] = num(scale_eps > 0 ? scale_sum / static_cast<double>(scale_eps) : NAN);
  k["episodes_not_done"] = not_done;
  k["episodes_with_static_contact"] = statics;
  k["throughput_cycles_per_h"] = ci_json(out.throughput);
  k["cycle_time_loss_s"] = ci_json(out.loss);
  return out;
}

// Controller ci paired with ssm (index ssm): the same episodes' differences.
ordered_json paired_vs_ssm(const ReportRuns& runs, std::size_t ci, std::size_t ssm) {
  std::vector<double> d_thr, d_loss;
  double ssm_thr = 0.0;
  for (const auto& [episode, v] : runs.by_episode) {
    if (v[ci] == nullptr || v[ssm] == nullptr) continue;
    const auto& a = *v[ci];
    const auto& b = *v[ssm];
    d_thr.push_back(get(a, "throughput_cycles_per_h", 0) - get(b, "throughput_cycles_per_h", 0));
    ssm_thr += get(b, "throughput_cycles_per_h", 0);
    if (a["cycle_time_loss_s"].is_number() && b["cycle_time_loss_s"].is_number())
      d_loss.push_back(a["cycle_time_loss_s"].get<double>() - b["cycle_time_loss_s"].get<double>());
  }
  const MeanCi dt = mean_ci(d_thr);
  ordered_json pj;
  pj["episodes"] = dt.n;
  pj["throughput_cycles_per_h"] = ci_json(dt);
  const double base = dt.n > 0 ? ssm_thr / static_cast<double>(dt.n) : NAN;
  pj["throughput_relative"] = ci_json({dt.mean / base, dt.half / base, dt.n});
  pj["cycle_time_loss_s"] = ci_json(mean_ci(d_loss));
  return pj;
}

// The ten worst: least separation first (nobody: last), then the longest violation.
ordered_json worst_runs(const std::vector<ordered_json>& r, const std::string& controller,
                        CaseFiles& case_of) {
  std::vector<const ordered_json*> order;
  for (const auto& j : r) order.push_back(&j);
  const auto sep = [](const ordered_json* j) {
    return (*j)["min_separation_m"].is_number() ? (*j)["min_separation_m"].get<double>() : 1e300;
  };
  std::stable_sort(order.begin(), order.end(), [&](const auto* a, const auto* b) {
    if (sep(a) != sep(b)) return sep(a) < sep(b);
    return get(*a, "ssm_violation_s", 0) > get(*b, "ssm_violation_s", 0);
  });
  ordered_json worst = ordered_json::array();
  for (std::size_t i = 0; i < std::min<std::size_t>(10, order.size()); ++i) {
    const auto& j = *order[i];
    worst.push_back({{"episode", j["episode"]},
                     {"min_separation_m", j["min_separation_m"]},
                     {"ssm_violation_s", j["ssm_violation_s"]},
                     {"contacts_moving", j["contacts_moving"]},
                     {"protective_stops", j["protective_stops"]},
                     {"done", j["done"]},
                     {"case", case_of(j, controller)}});
  }
  return worst;
}

// The searches beside the random sample: the worst each found, and the
// worst of as many sampled episodes (and of all of them).
ordered_json searches_json(const fs::path& dir, const CampaignSpec& c, const ReportRuns& runs) {
  ordered_json searches = ordered_json::array();
  std::vector<fs::path> search_files;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().rfind("search-", 0) == 0 && e.path().extension() == ".jsonl")
      search_files.push_back(e.path());
  std::sort(search_files.begin(), search_files.end());
  for (const fs::path& f : search_files) {
    std::string objective, controller;
    double best = std::numeric_limits<double>::infinity();
    long n = 0;
    ordered_json best_line;
    for (const ordered_json& j : read_json_lines(f.string())) {
      ++n;
      objective = j.value("search", std::string());
      controller = j.value("controller", std::string());
      if (get(j, "value", 1e300) < best) {
        best = get(j, "value", 1e300);
        best_line = j;
      }
    }
    if (n == 0) continue;
    const auto it = std::find(c.controllers.begin(), c.controllers.end(), controller);
    const bool separation = objective == "worst_separation";
    // The random sample's worst, by the same objective.
    double first_n = std::numeric_limits<double>::infinity(), all = first_n;
    if (it != c.controllers.end()) {
      for (const auto& j :
           runs.by_controller[static_cast<std::size_t>(it - c.controllers.begin())]) {
        const double v =
            separation
                ? (j["min_separation_m"].is_number() ? j["min_separation_m"].get<double>() : 1e3)
                : -get(j, "ssm_violation_s", 0);
        all = std::min(all, v);
        if (j["episode"].get<long>() < n) first_n = std::min(first_n, v);
      }
    }
    const std::string stem = f.stem().string();
    ordered_json sj;
    sj["objective"] = objective;
    sj["controller"] = controller;
    sj["evaluations"] = n;
    sj["unit"] = separation ? "least S (m)" : "-(time with S < S_p while moving) (s)";
    sj["search_worst"] = num(best);
    sj["random_worst_same_budget"] = num(first_n);
    sj["random_worst_all"] = num(all);
    sj["case"] = fs::exists(dir / "cases" / (stem + "-best.yaml"))
                     ? ordered_json("cases/" + stem + "-best.yaml")
                     : ordered_json();
    sj["best_x"] = best_line.contains("x") ? best_line["x"] : ordered_json();
    searches.push_back(sj);
  }
  return searches;
}

std::string link_html(const ordered_json& file) {
  return file.is_string() ? "<a href='" + html_escape(file.get<std::string>()) + "'>" +
                                html_escape(file.get<std::string>()) + "</a>"
                          : "–";
}

// report.html's table per controller (campaign.json's entries `per`).
std::string controllers_html(const CampaignSpec& c, const ordered_json& per,
                             const std::vector<ControllerNumbers>& numbers) {
  std::string h =
      "<h2>Per controller</h2><table><tr><th>controller</th><th>runs</th><th>contact while "
      "moving</th><th>contact at rest</th><th>S p0.1 / p1 / p50 (m)</th><th>episodes with S &lt; "
      "S<sub>p</sub></th><th>max S &lt; S<sub>p</sub> (s)</th><th>true: contact while moving / "
      "S &lt; S<sub>p</sub> within the assumptions / faster than v<sub>h</sub> / unseen "
      "(episodes)</th><th>episodes with a protective "
      "stop</th><th>episodes with a false stop</th><th>not done</th><th>throughput "
      "(cycles/h)</th><th>cycle-time loss (s)</th><th>vs "
      "ssm (paired)</th></tr>";
  for (std::size_t ci = 0; ci < c.controllers.size(); ++ci) {
    const auto& k = per[ci];
    std::string paired = "–";
    if (k.contains("paired_vs_ssm")) {
      const auto& rel = k["paired_vs_ssm"]["throughput_relative"];
      if (rel["mean"].is_number())
        paired = fmt(100 * rel["mean"].get<double>(), 1) + " % [" +
                 fmt(100 * rel["ci95"][0].get<double>(), 1) + ", " +
                 fmt(100 * rel["ci95"][1].get<double>(), 1) + "]";
    }
    const auto q = [&](const char* p) {
      return k["min_separation_m"][p].is_number() ? fmt(k["min_separation_m"][p].get<double>())
                                                  : "–";
    };
    const auto count = [&](const ordered_json& v) { return std::to_string(v.get<long>()); };
    const auto& truth = k["true_ssm_violation_s"];
    h += "<tr><td>" + html_escape(c.controllers[ci]) + "</td><td>" + count(k["episodes"]) +
         "</td><td>" + count(k["episodes_with_contact_moving"]) + "</td><td>" +
         count(k["episodes_with_contact_standstill"]) + "</td><td>" + q("p0.1") + " / " + q("p1") +
         " / " + q("p50") + "</td><td>" + count(k["ssm_violation_s"]["episodes_with_any"]) +
         "</td><td>" + fmt(k["ssm_violation_s"]["max"].get<double>(), 2) + "</td><td>" +
         count(k["true_episodes_with_contact_moving"]) + " / " +
         count(truth["episodes_within_assumptions"]) + " / " +
         count(truth["episodes_faster_than_v_h"]) + " / " + count(truth["episodes_unseen"]) +
         "</td><td>" + count(k["protective_stops"]["episodes_with_any"]) + "</td><td>" +
         count(k["false_stops"]["episodes_with_any"]) + "</td><td>" +
         count(k["episodes_not_done"]) + "</td><td>" + fmt(numbers[ci].throughput.mean, 1) + " ± " +
         fmt(numbers[ci].throughput.half, 1) + "</td><td>" + fmt(numbers[ci].loss.mean, 2) + " ± " +
         fmt(numbers[ci].loss.half, 2) + "</td><td>" + paired + "</td></tr>";
  }
  // Where each controller's time went, per episode.
  h += "</table><h2>Where the time went (s per episode)</h2><table><tr><th>controller</th>"
       "<th>moving</th><th>dwelling</th><th>held</th><th>suspended</th><th>protective "
       "stop</th><th>other</th><th>dwell thrown away</th><th>mean speed scale off a "
       "dwell</th></tr>";
  for (std::size_t ci = 0; ci < c.controllers.size(); ++ci) {
    const auto& k = per[ci];
    h += "<tr><td>" + html_escape(c.controllers[ci]) + "</td>";
    for (const auto& state : state_seconds(SimSummary{}))
      h += "<td>" + fmt(k["state_s_per_episode"][state.first].get<double>(), 2) + "</td>";
    h += "<td>" + fmt(k["dwell_lost_s_per_episode"].get<double>(), 2) + "</td><td>" +
         (k["mean_speed_scale"].is_number() ? fmt(k["mean_speed_scale"].get<double>(), 3) : "–") +
         "</td></tr>";
  }
  return h + "</table>";
}

// report.html's ten worst per controller, and the searches.
std::string worst_html(const CampaignSpec& c, const ordered_json& per,
                       const ordered_json& searches) {
  std::string h = "<h2>The ten worst episodes per controller</h2>";
  for (std::size_t ci = 0; ci < c.controllers.size(); ++ci) {
    h += "<h3>" + html_escape(c.controllers[ci]) +
         "</h3><table><tr><th>episode</th><th>least S (m)</th><th>S &lt; S<sub>p</sub> "
         "(s)</th><th>contact cycles</th><th>stops</th><th>done</th><th>case</th></tr>";
    for (const auto& w : per[ci]["worst"])
      h += "<tr><td>" + std::to_string(w["episode"].get<long>()) + "</td><td>" +
           (w["min_separation_m"].is_number() ? fmt(w["min_separation_m"].get<double>()) : "–") +
           "</td><td>" + fmt(w["ssm_violation_s"].get<double>(), 2) + "</td><td>" +
           std::to_string(w["contacts_moving"].get<long>()) + "</td><td>" +
           std::to_string(w["protective_stops"].get<long>()) + "</td><td>" +
           (w["done"].get<bool>() ? "yes" : "no") + "</td><td>" + link_html(w["case"]) +
           "</td></tr>";
    h += "</table>";
  }
  if (searches.empty()) return h;
  h += "<h2>The worst case, searched</h2><table><tr><th>objective</th><th>controller</th>"
       "<th>episodes searched</th><th>searched worst</th><th>random: worst of as many</th>"
       "<th>random: worst of all</th><th>case</th></tr>";
  for (const auto& sj : searches) {
    const auto v = [](const ordered_json& x) {
      return x.is_number() ? fmt(x.get<double>(), 4) : "–";
    };
    h += "<tr><td>" + html_escape(sj["objective"].get<std::string>()) + "</td><td>" +
         html_escape(sj["controller"].get<std::string>()) + "</td><td>" +
         std::to_string(sj["evaluations"].get<long>()) + "</td><td>" + v(sj["search_worst"]) +
         "</td><td>" + v(sj["random_worst_same_budget"]) + "</td><td>" + v(sj["random_worst_all"]) +
         "</td><td>" + link_html(sj["case"]) + "</td></tr>";
  }
  return h +
         "</table><p>Values: the least S (m), or minus the time with S &lt; S<sub>p</sub> while "
         "moving (s): smaller is worse.</p>";
}

}  // namespace

std::string write_campaign_report(const std::string& out_dir) {
  const fs::path dir(out_dir);
  const std::string results = (dir / "episodes.jsonl").string();
  if (!fs::exists(results))
    throw Error(results, 0, "", "no results to report (run the campaign, or --collect its parts)");
  const CampaignSpec c = read_campaign_spec(out_dir);
  const std::size_t nc = c.controllers.size();
  const ReportRuns runs = read_report_runs(results, c);
  ordered_json report;
  report["campaign"] = c.name;
  report["file"] = c.file;
  report["scenario"] = c.scenario_file;
  report["episodes_planned"] = c.episodes;
  report["errors"] = runs.errors;
  CaseFiles case_of(dir, c);
  const auto ssm_it = std::find(c.controllers.begin(), c.controllers.end(), "ssm");
  std::vector<ControllerNumbers> numbers;
  std::vector<std::vector<double>> seps;
  std::vector<MeanCi> throughput, loss;
  ordered_json per = ordered_json::array();
  for (std::size_t ci = 0; ci < nc; ++ci) {
    numbers.push_back(controller_numbers(c.controllers[ci], runs.by_controller[ci]));
    ordered_json& k = numbers.back().json;
    if (ssm_it != c.controllers.end() && c.controllers.begin() + static_cast<long>(ci) != ssm_it)
      k["paired_vs_ssm"] =
          paired_vs_ssm(runs, ci, static_cast<std::size_t>(ssm_it - c.controllers.begin()));
    k["worst"] = worst_runs(runs.by_controller[ci], c.controllers[ci], case_of);
    per.push_back(k);
    seps.push_back(numbers.back().separations);
    throughput.push_back(numbers.back().throughput);
    loss.push_back(numbers.back().loss);
  }
  report["controllers"] = per;
  const ordered_json searches = searches_json(dir, c, runs);
  report["searches"] = searches;
  const std::string json_text = report.dump(2) + "\n";
  write_file_atomically((dir / "campaign.json").string(), json_text);

  // report.html: the same numbers, and the figures inline (and as files: the README's).
  double top = 0.0;
  for (const auto& s : seps)
    if (!s.empty()) top = std::max(top, quantile(s, 0.99));
  top = std::clamp(std::ceil(top * 4.0) / 4.0, 0.5, 5.0);
  const std::string separation_figure = separation_svg(c.controllers, seps, top);
  const std::string throughput_figure = bars_svg(c.controllers, throughput, "task cycles per hour");
  std::string h =
      "<!doctype html><html><head><meta charset='utf-8'><title>campaign " + html_escape(c.name) +
      "</title><style>body{font-family:sans-serif;max-width:1000px;margin:2em auto}"
      "table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:3px 8px;text-align:right}"
      "th{background:#f4f4f4}td:first-child{text-align:left}</style></head><body>";
  h += "<h1>Campaign " + html_escape(c.name) + "</h1><p>" + html_escape(c.file) + " on " +
       html_escape(c.scenario_file) + ": " + std::to_string(runs.by_episode.size()) + " of " +
       std::to_string(c.episodes) + " episodes, " + std::to_string(runs.errors) +
       " runs in error. Every controller ran the same people (paired).</p>";
  h += controllers_html(c, per, numbers);
  h += "<h2>Least separation per episode</h2>" + separation_figure;
  h += "<h2>Throughput</h2>" + throughput_figure;
  h += "<h2>Cycle-time loss against nobody</h2>" +
       bars_svg(c.controllers, loss, "mean cycle time less the same controller's with nobody (s)");
  h += worst_html(c, per, searches);
  h += "<p>campaign.json has every number of this page. Rebuild: <code>dangerfield campaign "
       "--report " +
       html_escape(out_dir) + "</code>.</p></body></html>\n";
  write_file_atomically((dir / "report.html").string(), h);
  fs::create_directories(dir / "figures");
  write_file_atomically((dir / "figures" / "separation.svg").string(), separation_figure + "\n");
  write_file_atomically((dir / "figures" / "throughput.svg").string(), throughput_figure + "\n");
  return json_text;
}

}  // namespace dangerfield::sim
