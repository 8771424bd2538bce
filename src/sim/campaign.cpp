// Campaign files, the episodes' draws, their scenarios and their outcomes
// (docs/campaigns.md). The runner is campaign_runner.cpp, the report
// campaign_report.cpp.
#include "dangerfield/sim/campaign.hpp"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "dangerfield/io/skeleton_json.hpp"
#include "dangerfield/io/text_file.hpp"
#include "io/control_yaml.hpp"
#include "sim/campaign_detail.hpp"

namespace dangerfield::sim {
namespace {

namespace fs = std::filesystem;
using io::check;
using io::ConfigError;
using io::YamlMap;

constexpr long kMaxEpisodes = 100'000'000;
constexpr std::size_t kMaxChoices = 100;

// Keys, sane ranges and units, in CampaignParam order (docs/campaigns.md).
const std::array<CampaignParamInfo, kParamCount> kParams = {{
    {"people", "count", 1, kMaxCampaignPeople, "people", true},
    {"tracker", "rate_hz", 5, 120, "Hz", false},
    {"tracker", "latency_s", 0, 1, "s", false},
    {"tracker", "noise_m", 0, 0.1, "m", false},
    {"tracker", "dropout", 0, 0.5, "", false},
    {"tracker", "low_confidence", 0, 0.5, "", false},
    {"tracker", "loss_per_min", 0, 60, "per minute", false},
    {"tracker", "loss_s", 0, 10, "s", false},
    {"tracker", "layout", 0, 1, "", true},
    {"people", "entry", 0, 3, "", true},
    {"people", "entry_offset_m", -5, 5, "m", false},
    {"people", "heading_deg", -180, 180, "deg", false},
    {"people", "speed_mps", 0.1, 3, "m/s", false},
    {"people", "goal", 0, 0, "", true},  // the vocabulary's size: Campaign::goals
    {"people", "goal_angle_deg", -180, 180, "deg", false},
    {"people", "goal_radius_m", 0, 5, "m", false},
    {"people", "stop_distance_m", 0, 3, "m", false},
    {"people", "reach", 0, 2, "", true},
    {"people", "reach_height_m", 0.3, 2, "m", false},
    {"people", "stay_s", 0, 600, "s", false},
    {"people", "visits", 1, 10, "visits", true},
    {"people", "arrival_phase", 0, 10, "task cycles", false},
    {"people", "height_m", 1.2, 2.2, "m", false},
    {"people", "reach_per_min", 0, 60, "per minute", false},
    {"people", "reach_spread_m", 0, 1, "m", false},
    {"people", "shared_share", 0, 1, "", false},
    {"people", "shared_depth_m", 0, 1.5, "m", false},
    {"people", "reach_hold_s", 0.2, 30, "s", false},
}};
// Each parameter's value when the file leaves it out (documented).
const std::array<double, kParamCount> kDefaults = {1, 30,  0.05, 0, 0, 0,   0,   0.5, 0,   0,
                                                   0, 0,   1.2,  0, 0, 1.0, 0.5, 0,   1.0, 5,
                                                   1, 0.5, 1.75, 0, 0, 0,   0.3, 2};
const std::vector<std::string> kEntries = {"south", "east", "north", "west"};
const std::vector<std::string> kReaches = {"none", "left", "right"};
const std::vector<std::string> kLayouts = {"nite15", "azure_kinect32"};

// SplitMix64 (Steele, Lea, Flood 2014): the draws' generator, one stream per
// (seed, episode, slot), so that a parameter's draw does not move when
// another's distribution changes. Its uniforms and normals are computed
// here, not by <random>'s distributions (whose algorithms the standard
// leaves to the library): the same draws on every machine.
std::uint64_t mix(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}
struct Stream {
  std::uint64_t state;
  Stream(std::uint64_t seed, long k, long slot)
      : state(mix(mix(seed) ^ mix(static_cast<std::uint64_t>(k) * 0x632be59bd9b4e019ULL) ^
                  mix(static_cast<std::uint64_t>(slot) + 0x165667b19e3779f9ULL))) {}
  std::uint64_t next() { return mix(state += 0x9e3779b97f4a7c15ULL); }
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }  // [0, 1)
  double normal() {                                                           // Box-Muller
    const double u1 = 1.0 - uniform(), u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
  }
};

// Draws are kept to 1e-4 of their unit: short lines, exact in the files.
double round4(double v) { return std::round(v * 1e4) / 1e4; }

// The streams of the people's work reaches (person i: kWorkStream + i), apart
// from every slot's; and at most this many reaches a visit (10 visits of
// them and their walks stay inside a timeline's 10 000 events).
constexpr long kWorkStream = 1L << 40;
constexpr std::size_t kMaxWorkReaches = 450;

double draw(const Distribution& d, bool integer, Stream& s) {
  switch (d.kind) {
    case Distribution::Kind::kFixed:
      return d.a;
    case Distribution::Kind::kUniform:
      if (integer) return d.a + std::floor(s.uniform() * (d.b - d.a + 1.0));
      return round4(d.a + (d.b - d.a) * s.uniform());
    case Distribution::Kind::kNormal: {
      double v = d.a;
      for (int i = 0; i < 1000; ++i) {  // truncated by rejection; clamped if it never lands
        v = d.a + d.b * s.normal();
        if (v >= d.lo && v <= d.hi) break;
      }
      v = std::clamp(v, d.lo, d.hi);
      return integer ? std::round(v) : round4(v);
    }
    case Distribution::Kind::kChoice: {
      double total = 0.0;
      for (std::size_t i = 0; i < d.values.size(); ++i)
        total += d.weights.empty() ? 1.0 : d.weights[i];
      double u = s.uniform() * total;
      for (std::size_t i = 0; i < d.values.size(); ++i) {
        u -= d.weights.empty() ? 1.0 : d.weights[i];
        if (u < 0.0) return d.values[i];
      }
      return d.values.back();
    }
  }
  return d.a;
}

// The vocabulary of a named parameter; empty for a number.
const std::vector<std::string>* names_of(const Campaign& c, int param) {
  if (param == kEntry) return &kEntries;
  if (param == kReach) return &kReaches;
  if (param == kLayout) return &kLayouts;
  if (param == kGoal) return &c.goals;
  return nullptr;
}

// One value of a parameter in the file: a number in its range, or a name of its vocabulary.
double read_value(const Campaign& c, int param, const std::string& file, const YAML::Node& n,
                  const std::string& path) {
  const CampaignParamInfo& info = kParams[static_cast<std::size_t>(param)];
  if (const auto* names = names_of(c, param)) {
    const std::string v = io::as_string(file, n, path);
    const auto it = std::find(names->begin(), names->end(), v);
    if (it == names->end()) {
      std::string list;
      for (const auto& x : *names) list += (list.empty() ? "" : ", ") + x;
      throw ConfigError(file, io::line_of(n), path,
                        "expected one of " + list + ", got " + io::excerpt(v));
    }
    return static_cast<double>(it - names->begin());
  }
  const double v = io::as_double(file, n, path);
  if (!(v >= info.lo && v <= info.hi))
    throw ConfigError(file, io::line_of(n), path,
                      "expected a value in [" + shortest(info.lo) + ", " + shortest(info.hi) +
                          "] " + info.unit + ", got " + shortest(v));
  if (info.integer && v != std::round(v))
    throw ConfigError(file, io::line_of(n), path, "expected an integer, got " + shortest(v));
  return v;
}

// A parameter's distribution: a bare value, or one of uniform, normal, choice, fixed.
Distribution read_distribution(const Campaign& c, YamlMap& section, int param) {
  const CampaignParamInfo& info = kParams[static_cast<std::size_t>(param)];
  const std::string key = info.key;
  const YAML::Node node = section.optional(key);
  const std::string& file = section.file();
  const std::string path = section.child(key);
  Distribution d;
  if (!node) {
    d.a = kDefaults[static_cast<std::size_t>(param)];
    return d;
  }
  if (!node.IsMap()) {
    d.a = read_value(c, param, file, node, path);
    return d;
  }
  YamlMap m(file, node, path);
  int kinds = 0;
  for (const char* k : {"uniform", "normal", "choice", "fixed"}) kinds += m.has(k) ? 1 : 0;
  if (kinds != 1) m.fail("", "expected exactly one of uniform, normal, choice or fixed");
  const bool named = names_of(c, param) != nullptr;
  if (m.has("fixed")) {
    d.a = read_value(c, param, file, m.optional("fixed"), m.child("fixed"));
  } else if (m.has("choice")) {
    d.kind = Distribution::Kind::kChoice;
    const std::vector<YAML::Node> list = m.seq("choice");
    if (list.empty() || list.size() > kMaxChoices)
      m.fail("choice", "a list of 1 to " + std::to_string(kMaxChoices) + " values");
    for (std::size_t i = 0; i < list.size(); ++i)
      d.values.push_back(
          read_value(c, param, file, list[i], m.child("choice") + "[" + std::to_string(i) + "]"));
    if (m.has("weights")) {
      d.weights = io::as_doubles(file, m.optional("weights"), m.child("weights"),
                                 static_cast<int>(d.values.size()));
      double total = 0.0;
      for (double w : d.weights) {
        check(std::isfinite(w) && w >= 0.0, m, "weights", "finite weights >= 0");
        total += w;
      }
      check(total > 0.0, m, "weights", "weights with a positive sum");
    }
  } else {
    const bool uniform = m.has("uniform");
    const std::string k = uniform ? "uniform" : "normal";
    if (named) m.fail(k, "a name: give choice or fixed");
    const auto ab = io::as_doubles(file, m.optional(k), m.child(k), 2);
    d.a = ab[0];
    d.b = ab[1];
    const std::string range = "[" + shortest(info.lo) + ", " + shortest(info.hi) + "] " + info.unit;
    if (uniform) {
      d.kind = Distribution::Kind::kUniform;
      check(d.a >= info.lo && d.b <= info.hi && d.a <= d.b, m, k,
            "[a, b] with a <= b within " + range);
      if (info.integer)
        check(d.a == std::round(d.a) && d.b == std::round(d.b), m, k, "integer bounds");
    } else {
      d.kind = Distribution::Kind::kNormal;
      check(d.a >= info.lo && d.a <= info.hi, m, k, "[mean, sd] with the mean within " + range);
      check(std::isfinite(d.b) && d.b > 0.0, m, k, "[mean, sd] with sd > 0");
      d.lo = m.has("min") ? m.get_double("min") : info.lo;
      d.hi = m.has("max") ? m.get_double("max") : info.hi;
      check(d.lo >= info.lo && d.lo < d.hi, m, "min", "a bound within " + range + " below max");
      check(d.hi <= info.hi, m, "max", "a bound within " + range);
    }
  }
  m.finish();
  return d;
}

std::string campaign_name_check(const std::string& name) {
  const bool ok =
      !name.empty() && name.size() <= 100 && std::all_of(name.begin(), name.end(), [](char ch) {
        return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '-' || ch == '.';
      });
  return ok ? "" : "1 to 100 letters, digits, _ - or .";
}

}  // namespace

std::string shortest(double v) {
  if (!std::isfinite(v)) return std::isnan(v) ? ".nan" : (v > 0 ? ".inf" : "-.inf");
  char buf[64];
  // Plain decimals where they are short (-90, 0.0925), else the shortest %g.
  if (v == 0.0 || (std::abs(v) >= 1e-4 && std::abs(v) < 1e15)) {
    for (int d = 0; d <= 17; ++d) {
      std::snprintf(buf, sizeof buf, "%.*f", d, v);
      if (std::strtod(buf, nullptr) == v) return buf;
    }
  }
  for (int p = 1; p <= 17; ++p) {
    std::snprintf(buf, sizeof buf, "%.*g", p, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

const CampaignParamInfo& param_info(int param) {
  return kParams.at(static_cast<std::size_t>(param));
}

std::pair<double, double> Distribution::box() const {
  switch (kind) {
    case Kind::kUniform:
      return {a, b};
    case Kind::kNormal:
      return {lo, hi};
    case Kind::kChoice:
      return {*std::min_element(values.begin(), values.end()),
              *std::max_element(values.begin(), values.end())};
    case Kind::kFixed:
      break;
  }
  return {a, a};
}

int Campaign::param_of_slot(int slot) const {
  if (slot < kEpisodeParams) return slot;
  const int visits = kEpisodeParams + kPersonParams * max_people;
  if (slot < visits) return kEntry + (slot - kEpisodeParams) % kPersonParams;
  return kReachPerMin + (slot - visits) % kWorkParams;
}

int Campaign::slot_of(int person, int param) const {
  if (param < kEntry) return param;
  if (param < kReachPerMin) return kEpisodeParams + person * kPersonParams + (param - kEntry);
  return kEpisodeParams + kPersonParams * max_people + person * kWorkParams +
         (param - kReachPerMin);
}

std::string set_scenario_key(const std::string& text, const std::string& file,
                             const std::string& key, const std::string& value) {
  YAML::Node root = YAML::Clone(io::load_yaml_text(text, file));
  const std::size_t dot = key.find('.');
  const YAML::Node scalar = YAML::Load(value);
  if (dot == std::string::npos) {
    root[key] = scalar;
  } else {
    const std::string section = key.substr(0, dot), name = key.substr(dot + 1);
    if (!root[section]) root[section] = YAML::Node(YAML::NodeType::Map);
    root[section][name] = scalar;
  }
  YAML::Emitter out;
  out << root;
  return std::string(out.c_str()) + "\n";
}

void apply_settings(Campaign& c, const std::vector<std::string>& settings) {
  for (const std::string& spec : settings) {
    const std::size_t eq = spec.find('=');
    const std::string key = eq == std::string::npos ? "" : spec.substr(0, eq);
    const std::string value = eq == std::string::npos ? "" : spec.substr(eq + 1);
    const auto name_ok = [](const std::string& k) {
      const std::size_t dot = k.find('.');
      const auto word = [](const std::string& w) {
        return !w.empty() && w.size() <= 64 && std::all_of(w.begin(), w.end(), [](char ch) {
          return std::islower(static_cast<unsigned char>(ch)) ||
                 std::isdigit(static_cast<unsigned char>(ch)) || ch == '_';
        });
      };
      return dot == std::string::npos ? word(k) : word(k.substr(0, dot)) && word(k.substr(dot + 1));
    };
    if (!name_ok(key) || value.empty() || value.size() > 200 ||
        value.find_first_of("\n{}[]:#,&*!|>'\"%@`") != std::string::npos)
      throw Error("--set",
                  "KEY=VALUE with KEY a scenario key (generator.guard_alpha, seed) and "
                  "VALUE a number, true/false or a name, got " +
                      io::excerpt(spec));
    // People and the task are the campaign's: not these.
    for (const char* own : {"person", "people", "max_people", "task", "controller", "name"})
      if (key == own || key.rfind(std::string(own) + ".", 0) == 0)
        throw Error("--set", std::string("a key other than ") + own +
                                 " (the campaign makes it), got " + io::excerpt(spec));
    const std::string text = set_scenario_key(c.scenario_text, c.scenario_file, key, value);
    try {
      c.base = parse_scenario(text, c.scenario_file, c.base);
    } catch (const Error& e) {  // its line is the edited text's: the key and what was expected
      throw Error("--set", spec + ": " + (e.key().empty() ? "" : e.key() + ": ") + e.expected());
    }
    c.scenario_text = text;
    c.settings.push_back(spec);
  }
}

Campaign load_campaign(const std::string& path) {
  return parse_campaign(io::read_text_file(path, io::kMaxYamlBytes), path);
}

Campaign parse_campaign(const std::string& text, const std::string& path) {
  Campaign c;
  c.file = path;
  YamlMap root(path, io::load_yaml_text(text, path), "");
  c.name = root.get_string("name", fs::path(path).stem().string());
  if (const std::string why = campaign_name_check(c.name); !why.empty())
    root.fail("name", "expected " + why + ", got " + io::excerpt(c.name));
  // The base scenario, relative to the campaign file.
  fs::path scenario = root.get_string("scenario");
  if (scenario.is_relative()) scenario = fs::path(path).parent_path() / scenario;
  c.scenario_file = scenario.lexically_normal().string();
  try {
    c.scenario_text = io::read_text_file(c.scenario_file, io::kMaxYamlBytes);
    c.base = parse_scenario(c.scenario_text, c.scenario_file);
  } catch (const ConfigError&) {
    throw;
  } catch (const std::exception& e) {
    root.fail("scenario", e.what());
  }
  if (!c.base.replay.empty())
    root.fail("scenario", "a scenario of synthetic people (or nobody), not a recording");
  // The controllers: each episode runs every one on the same people.
  const std::vector<YAML::Node> ctrl = root.seq("controllers");
  if (ctrl.empty() || ctrl.size() > 16) root.fail("controllers", "a list of 1 to 16 controllers");
  for (std::size_t i = 0; i < ctrl.size(); ++i) {
    const std::string key = root.child("controllers") + "[" + std::to_string(i) + "]";
    const std::string name = io::as_string(path, ctrl[i], key);
    Controller parsed;
    if (!controller_from_string(name, parsed))
      throw ConfigError(path, io::line_of(ctrl[i]), key,
                        "expected " + controller_name_list() + ", got " + io::excerpt(name));
    if (const std::string problem = controller_task_problem(parsed, c.base.task); !problem.empty())
      throw ConfigError(path, io::line_of(ctrl[i]), key, problem);
    if (std::find(c.controllers.begin(), c.controllers.end(), name) != c.controllers.end())
      throw ConfigError(path, io::line_of(ctrl[i]), key, "a controller not listed before");
    c.controllers.push_back(name);
  }
  const YAML::Node episodes = root.required("episodes");
  const double n = io::as_double(path, episodes, root.child("episodes"));
  check(n >= 1 && n <= kMaxEpisodes && n == std::round(n), root, "episodes",
        "an integer in [1, " + std::to_string(kMaxEpisodes) + "]");
  c.episodes = static_cast<long>(n);
  const double seed = io::as_double(path, root.required("seed"), root.child("seed"));
  check(seed >= 0 && seed <= 9007199254740992.0 && seed == std::round(seed), root, "seed",
        "an integer in [0, 2^53]");
  c.seed = static_cast<std::uint64_t>(seed);
  c.duration_s = io::in_range(root, "duration_s", c.base.duration_s, 1.0, 3600.0, "s");
  c.entry_distance_m = io::in_range(root, "entry_distance_m", c.entry_distance_m, 1.0, 20.0, "m");
  // The named places on the floor: the goal's vocabulary, then across and random.
  if (root.has("places")) {
    YamlMap places = root.map("places");
    for (const auto& kv : places.node()) {
      const std::string name = kv.first.as<std::string>();
      if (name == "across" || name == "random")
        places.fail(name, "a name other than across and random (built in)");
      const auto xy = io::as_doubles(path, places.optional(name), places.child(name), 2);
      check(std::hypot(xy[0], xy[1]) <= 20.0, places, name, "a point within 20 m of the base (m)");
      c.places.push_back({name, {xy[0], xy[1]}});
    }
    places.finish();
  }
  for (const auto& p : c.places) c.goals.push_back(p.first);
  c.goals.push_back("across");
  c.goals.push_back("random");
  // The distributions, section by section.
  for (const char* section : {"people", "tracker"}) {
    if (!root.has(section)) {
      for (int p = 0; p < kParamCount; ++p)
        if (std::string(kParams[static_cast<std::size_t>(p)].section) == section)
          c.dist[static_cast<std::size_t>(p)].a = kDefaults[static_cast<std::size_t>(p)];
      continue;
    }
    YamlMap m = root.map(section);
    for (int p = 0; p < kParamCount; ++p)
      if (std::string(kParams[static_cast<std::size_t>(p)].section) == section) {
        c.dist[static_cast<std::size_t>(p)] = read_distribution(c, m, p);
        if (p >= kReachPerMin && m.has(kParams[static_cast<std::size_t>(p)].key)) c.work = true;
      }
    m.finish();
  }
  c.max_people = static_cast<int>(c.dist[kPeopleCount].upper());
  root.finish();
  return c;
}

EpisodeDraw draw_episode(const Campaign& c, long k) {
  EpisodeDraw d;
  d.episode = k;
  d.seed = static_cast<std::uint32_t>(Stream(c.seed, k, -1).next() & 0x7fffffffU);
  d.x.resize(static_cast<std::size_t>(c.dimension()));
  for (int slot = 0; slot < c.dimension(); ++slot) {
    const int param = c.param_of_slot(slot);
    Stream s(c.seed, k, slot);
    d.x[static_cast<std::size_t>(slot)] = draw(c.dist[static_cast<std::size_t>(param)],
                                               kParams[static_cast<std::size_t>(param)].integer, s);
  }
  return d;
}

std::vector<double> snap_draw(const Campaign& c, std::vector<double> x) {
  x.resize(static_cast<std::size_t>(c.dimension()), 0.0);
  for (int slot = 0; slot < c.dimension(); ++slot) {
    const int param = c.param_of_slot(slot);
    const Distribution& d = c.dist[static_cast<std::size_t>(param)];
    double& v = x[static_cast<std::size_t>(slot)];
    if (!std::isfinite(v)) v = d.lower();
    v = std::clamp(v, d.lower(), d.upper());
    if (d.kind == Distribution::Kind::kChoice) {  // the nearest allowed value
      double best = d.values.front();
      for (double a : d.values)
        if (std::abs(a - v) < std::abs(best - v)) best = a;
      v = best;
    } else {
      v = kParams[static_cast<std::size_t>(param)].integer ? std::round(v) : round4(v);
    }
  }
  return x;
}

CampaignBaseline run_baseline(const Campaign& c) {
  CampaignBaseline b;
  Scenario empty = c.base;
  empty.people.clear();
  empty.duration_s = c.duration_s;
  RunOptions quiet;
  quiet.keep_records = false;
  quiet.stop_when_done = true;
  const auto mean_cycle = [&](const Scenario& sc, const std::string& what) {
    const SimSummary s = run_scenario(sc, quiet).summary;
    if (s.cycles_completed == 0)
      throw Error(c.file, 0, "scenario",
                  what + " completes no task cycle in duration_s = " + shortest(c.duration_s) +
                      " s with nobody in the cell: no cycle time to compare with");
    return s.cycle_time_mean_s;
  };
  b.nominal_cycle_s = mean_cycle(empty, "the scenario's controller");
  for (const std::string& name : c.controllers) {
    Scenario sc = empty;
    controller_from_string(name, sc.supervisor.controller);
    b.cycle_time_s.push_back(mean_cycle(sc, name));
  }
  return b;
}

// ---- the episode's people ---------------------------------------------------------------

namespace {

using Vec2 = Eigen::Vector2d;

YAML::Node flow_seq(std::initializer_list<double> v) {
  YAML::Node n(YAML::NodeType::Sequence);
  for (double x : v) n.push_back(shortest(x));
  n.SetStyle(YAML::EmitterStyle::Flow);
  return n;
}

double deg_of(const Vec2& v) { return std::atan2(v.y(), v.x()) * 180.0 / M_PI; }

// Work while they stay (reach_per_min > 0 and a hand to reach with): from
// arrival to leaving, reaches start after exponential pauses, hand after
// hand (the first the `reach` one); each goes to their own work (within
// reach_spread_m of the goal point) or, with shared_share, shared_depth_m
// past it toward the base (the shared area), stays 0.5-1.5 reach_hold_s,
// and the hand comes back before the next. x: CampaignParam values from kEntry.
struct WorkReach {
  double at_s, move_s, hold_s;
  bool right;
  Vec3 point;
};
std::vector<WorkReach> work_reaches(const double* x, const Vec2& target, double floor_z,
                                    double from, double until, Stream& s) {
  const auto& p = [&](int param) { return x[param - kEntry]; };
  std::vector<WorkReach> out;
  const double rate = p(kReachPerMin) / 60.0;
  bool right = static_cast<int>(p(kReach)) == 2;
  const Vec2 in = target.norm() > 1e-9 ? Vec2(-target.normalized()) : Vec2(-1.0, 0.0);
  double t = from;
  while (out.size() < kMaxWorkReaches) {
    t += -std::log(1.0 - s.uniform()) / rate;
    WorkReach w;
    w.move_s = round4(0.6 + 0.6 * s.uniform());
    w.hold_s = round4(p(kReachHoldS) * (0.5 + s.uniform()));
    const bool shared = s.uniform() < p(kSharedShare);
    const double a = 2.0 * M_PI * s.uniform(), r = p(kReachSpreadM) * std::sqrt(s.uniform());
    const Vec2 around = r * Vec2(std::cos(a), std::sin(a));
    const Vec2 xy =
        shared ? Vec2(target + p(kSharedDepthM) * in + 0.5 * around) : Vec2(target + around);
    w.at_s = round4(t);
    if (w.at_s + 2.0 * w.move_s + w.hold_s > until) break;
    w.right = right;
    w.point = Vec3(round4(xy.x()), round4(xy.y()), round4(floor_z + p(kReachHeightM)));
    out.push_back(w);
    t = w.at_s + 2.0 * w.move_s + w.hold_s;
    right = !right;
  }
  return out;
}

// One person's motion, from their slots of the draw: they start at their
// side of the cell and, per visit, walk to their goal (or across), stop
// short of it, face it (turned by heading), maybe reach to it or work there
// (work_reaches), stay, and walk back; visit v reaches the goal at
// (arrival_phase + v) nominal cycles, or as soon as they are back from the
// one before. Times and points are kept to 1e-4 (round4), so that the case
// file's text reads back as exactly these values.
PersonParams person_motion(const Campaign& c, const double* x, double cycle_s, Stream& work) {
  const auto& p = [&](int param) { return x[param - kEntry]; };
  const std::array<Vec2, 4> sides = {Vec2(0, -1), Vec2(1, 0), Vec2(0, 1), Vec2(-1, 0)};
  const Vec2 u = sides[static_cast<std::size_t>(p(kEntry))];
  const Vec2 n(-u.y(), u.x());
  const Vec2 start = (c.entry_distance_m * u + p(kEntryOffsetM) * n).unaryExpr(&round4);
  const int goal = static_cast<int>(p(kGoal));
  const bool across = c.goals[static_cast<std::size_t>(goal)] == "across";
  const bool random = c.goals[static_cast<std::size_t>(goal)] == "random";
  Vec2 target;
  if (random) {
    const double a = p(kGoalAngleDeg) * M_PI / 180.0;
    target = (p(kGoalRadiusM) * Vec2(std::cos(a), std::sin(a))).unaryExpr(&round4);
  } else if (!across) {
    const auto& xy = c.places[static_cast<std::size_t>(goal)].second;
    target = Vec2(xy[0], xy[1]);
  }
  const double speed = p(kSpeedMps);
  const int reach = static_cast<int>(p(kReach));
  const double stay = p(kStayS);
  PersonParams person;
  person.start = Vec3(start.x(), start.y(), 0.0);
  person.heading_deg = round4(deg_of(-u));
  person.height = p(kHeightM);
  person.floor_z = c.base.floor_z_m;
  std::vector<PersonAction>& timeline = person.timeline;
  const auto walk_to = [&](double at, const Vec2& to) -> PersonAction& {
    PersonAction& a = timeline.emplace_back();
    a.at_s = round4(at);
    a.point = Vec3(to.x(), to.y(), 0.0);
    a.speed = speed;
    return a;
  };
  const auto arm = [&](double at, PersonAction::Kind kind, bool right, double duration_s,
                       const Vec3& point) {
    PersonAction& a = timeline.emplace_back();
    a.at_s = round4(at);
    a.kind = kind;
    a.point = point;
    a.right_arm = right;
    a.duration_s = duration_s;
  };
  Vec2 here = start, far = (-c.entry_distance_m * u + p(kEntryOffsetM) * n).unaryExpr(&round4);
  double free_at = 0.0;  // when they are back at their side
  for (int v = 0; v < static_cast<int>(p(kVisits)); ++v) {
    const double due = (p(kArrivalPhase) + v) * cycle_s;
    if (across) {  // across the cell to the other side, mid-way when due
      const double walk = (far - here).norm() / speed;
      const double at = std::max(free_at, due - 0.5 * walk);
      walk_to(at, far);
      std::swap(here, far);
      free_at = at + walk + stay;
      continue;
    }
    // Stop stop_distance_m short of the goal point, on the way from here.
    const Vec2 away = (here - target).norm() > 1e-9 ? Vec2((here - target).normalized()) : u;
    const Vec2 stop = (target + p(kStopDistanceM) * away).unaryExpr(&round4);
    const double walk = (stop - here).norm() / speed;
    const double at = std::max(free_at, due - walk);
    walk_to(at, stop).face_deg =
        round4(std::clamp(deg_of(target - stop) + p(kHeadingDeg), -360.0, 360.0));
    const double arrive = at + walk;
    double leave = arrive + stay;
    if (reach > 0 && p(kReachPerMin) > 0.0) {
      // Work: reaches over the stay, each hand back before the next.
      for (const WorkReach& w :
           work_reaches(x, target, c.base.floor_z_m, arrive, arrive + stay, work)) {
        arm(w.at_s, PersonAction::Kind::kReach, w.right, w.move_s, w.point);
        arm(w.at_s + w.move_s + w.hold_s, PersonAction::Kind::kLowerArm, w.right, w.move_s,
            Vec3::Zero());
      }
    } else if (reach > 0) {
      const double move = round4(std::clamp(stay / 3.0, 0.2, 1.0));
      const Vec3 point(target.x(), target.y(), round4(c.base.floor_z_m + p(kReachHeightM)));
      arm(arrive + 0.1, PersonAction::Kind::kReach, reach != 1, round4(move), point);
      const double lower = std::max(arrive + 0.1 + move, arrive + stay - move);
      arm(lower, PersonAction::Kind::kLowerArm, reach != 1, round4(move), Vec3::Zero());
      leave = std::max(leave, lower + move);
    }
    walk_to(leave, here);
    free_at = leave + walk;
  }
  return person;
}

// The tracker's numbers in CampaignParam order from kRateHz (their keys:
// kParams'), the draw's slots and the case file's tracker: keys alike.
constexpr double TrackerParams::*kTrackerNumbers[] = {
    &TrackerParams::rate_hz, &TrackerParams::latency_s,      &TrackerParams::noise_m,
    &TrackerParams::dropout, &TrackerParams::low_confidence, &TrackerParams::loss_per_min,
    &TrackerParams::loss_s};
static_assert(std::size(kTrackerNumbers) == kLayout - kRateHz);

// A person as a scenario file's entry of people: (the reader's keys), every
// number in its shortest exact text; `body` gives the base person's body keys.
YAML::Node person_yaml(const ScenarioPerson& person, const YAML::Node& body) {
  const PersonParams& m = person.motion;
  YAML::Node out(YAML::NodeType::Map);
  out["start"] = flow_seq({m.start.x(), m.start.y()});
  out["heading_deg"] = shortest(m.heading_deg);
  out["height"] = shortest(m.height);
  for (const char* k : {"radii", "min_confidence", "parts", "surface_cloud_m"})
    if (body && body[k]) out[k] = YAML::Clone(body[k]);
  YAML::Node timeline(YAML::NodeType::Sequence);
  for (const PersonAction& a : m.timeline) {
    YAML::Node e(YAML::NodeType::Map);
    e["at"] = shortest(a.at_s);
    const char* side = a.right_arm ? "right" : "left";
    switch (a.kind) {
      case PersonAction::Kind::kWalkTo:
        e["walk_to"] = flow_seq({a.point.x(), a.point.y()});
        e["speed"] = shortest(a.speed);
        if (a.face_deg) e["face_deg"] = shortest(*a.face_deg);
        break;
      case PersonAction::Kind::kReach:
      case PersonAction::Kind::kGuide:
        e[a.kind == PersonAction::Kind::kReach ? "reach" : "guide_to"] =
            flow_seq({a.point.x(), a.point.y(), a.point.z()});
        e["arm"] = side;
        e["duration_s"] = shortest(a.duration_s);
        break;
      case PersonAction::Kind::kLowerArm:
      case PersonAction::Kind::kRelease:
        e[a.kind == PersonAction::Kind::kLowerArm ? "lower_arm" : "release"] = side;
        e["duration_s"] = shortest(a.duration_s);
        break;
    }
    e.SetStyle(YAML::EmitterStyle::Flow);
    timeline.push_back(e);
  }
  out["timeline"] = timeline;
  const TrackerParams& t = person.tracker;
  YAML::Node tracker(YAML::NodeType::Map);
  for (std::size_t k = 0; k < std::size(kTrackerNumbers); ++k)
    tracker[kParams[kRateHz + k].key] = shortest(t.*kTrackerNumbers[k]);
  tracker["layout"] = t.layout.name;
  tracker.SetStyle(YAML::EmitterStyle::Flow);
  out["tracker"] = tracker;
  return out;
}

// The episode's people (person i from their slots of the draw), each with
// the base person's body (radii, confidence), or the default one.
std::vector<ScenarioPerson> episode_people(const Campaign& c, const CampaignBaseline& baseline,
                                           const EpisodeDraw& draw) {
  std::vector<ScenarioPerson> people;
  const int count = static_cast<int>(draw.x[kPeopleCount]);
  for (int i = 0; i < count; ++i) {
    // The person's values in CampaignParam order from kEntry; work's defaults without work.
    std::array<double, kParamCount - kEntry> x{};
    for (int param = kEntry; param < kParamCount; ++param)
      x[static_cast<std::size_t>(param - kEntry)] =
          param < kReachPerMin || c.work ? draw.x[static_cast<std::size_t>(c.slot_of(i, param))]
                                         : kDefaults[static_cast<std::size_t>(param)];
    Stream work(c.seed, draw.episode, kWorkStream + i);
    ScenarioPerson& person = people.emplace_back();
    person.id = i;
    person.motion = person_motion(c, x.data(), baseline.nominal_cycle_s, work);
    if (!c.base.people.empty()) {
      person.radii = c.base.people.front().radii;
      person.min_confidence = c.base.people.front().min_confidence;
    }
    TrackerParams& t = person.tracker;
    for (std::size_t k = 0; k < std::size(kTrackerNumbers); ++k)
      t.*kTrackerNumbers[k] = draw.x[kRateHz + k];
    t.layout = io::skeleton_layout(kLayouts.at(static_cast<std::size_t>(draw.x[kLayout])));
  }
  return people;
}

std::string episode_name(const Campaign& c, const EpisodeDraw& draw) {
  char name[160];
  std::snprintf(name, sizeof name, "%s episode %ld", c.name.c_str(), draw.episode);
  return name;
}

// A relative file of the base (relative to its directory) as seen from dir.
std::string rebased(const std::string& value, const fs::path& base_dir, const fs::path& dir) {
  const fs::path p(value);
  if (p.is_absolute()) return value;
  return fs::relative(fs::absolute(base_dir / p).lexically_normal(), fs::absolute(dir)).string();
}

}  // namespace

std::string case_file_name(long episode, const std::string& controller) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "ep%06ld-", episode);
  return buf + controller + ".yaml";
}

namespace {

// The case file's text of an episode whose people are made (episode_people).
std::string episode_yaml(const Campaign& c, const EpisodeDraw& draw,
                         const std::vector<ScenarioPerson>& people, const std::string& controller,
                         const std::string& dir) {
  YAML::Node root = YAML::Clone(io::load_yaml_text(c.scenario_text, c.scenario_file));
  const fs::path base_dir = fs::path(c.scenario_file).parent_path();
  // The body of the base's person (radii, min_confidence, parts, cloud) for everyone.
  YAML::Node body;
  if (root["person"])
    body = YAML::Clone(root["person"]);
  else if (root["people"] && root["people"].size() > 0)
    body = YAML::Clone(root["people"][0]);
  root.remove("person");
  root.remove("people");
  root.remove("max_people");
  root["name"] = episode_name(c, draw);
  root["duration_s"] = shortest(c.duration_s);
  root["end_when_done"] = true;  // as the episode: its line's stops and throughput
  root["seed"] = std::to_string(draw.seed);
  root["controller"] = controller;
  // The stale bound follows each episode's tracker (stale_bound_s).
  if (root["supervisor"] && root["supervisor"]["max_obstacle_age_s"])
    root["supervisor"].remove("max_obstacle_age_s");
  // The base's files, seen from dir.
  if (YAML::Node s = root["static_obstacles"]; s && s.IsScalar()) {
    root["static_obstacles"] = rebased(s.as<std::string>(), base_dir, dir);
  } else if (s && s.IsSequence()) {
    for (YAML::Node o : s)
      if (o["file"]) o["file"] = rebased(o["file"].as<std::string>(), base_dir, dir);
  }
  if (!people.empty()) {
    YAML::Node list(YAML::NodeType::Sequence);
    for (const ScenarioPerson& person : people) list.push_back(person_yaml(person, body));
    root["people"] = list;
  }
  YAML::Emitter out;
  out << root;
  std::string text = "# Episode " + std::to_string(draw.episode) + " of campaign " + c.name + " (" +
                     c.file + ") under " + controller + ", from " + c.scenario_file +
                     ".\n# Replay it: dangerfield sim THIS_FILE\n";
  return text + out.c_str() + "\n";
}

}  // namespace

std::string episode_scenario_yaml(const Campaign& c, const CampaignBaseline& baseline,
                                  const EpisodeDraw& draw, const std::string& controller,
                                  const std::string& dir) {
  return episode_yaml(c, draw, episode_people(c, baseline, draw), controller, dir);
}

Scenario episode_scenario(const Campaign& c, const CampaignBaseline& baseline,
                          const EpisodeDraw& draw, const std::string& controller,
                          const std::string& file) {
  // What episode_scenario_yaml writes, as values: the base under the
  // controller, this episode's name, length, seed and people, the stale
  // bound following their trackers, the base's max_people left out.
  Scenario s = with_controller(c.base, controller, "controller");
  s.file = file;
  s.name = episode_name(c, draw);
  s.duration_s = c.duration_s;
  s.end_when_done = true;
  s.seed = draw.seed;
  s.max_people = PeopleTracks::kDefaultMaxPeople;
  return with_people(std::move(s), episode_people(c, baseline, draw));
}

EpisodeOutcome run_episode(const Campaign& c, const CampaignBaseline& baseline,
                           const EpisodeDraw& draw, int controller, const std::string& cases_dir,
                           const std::string& case_name) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::string& name = c.controllers.at(static_cast<std::size_t>(controller));
  const std::string dir =
      cases_dir.empty() ? fs::path(c.scenario_file).parent_path().string() : cases_dir;
  const std::string base_name = case_name.empty() ? case_file_name(draw.episode, name) : case_name;
  const std::string file = (fs::path(dir) / base_name).string();
  // The episode is the scenario its case file holds (built as a value; the
  // file, read as `sim` reads it, is the same scenario: test_campaign).
  const Scenario sc = episode_scenario(c, baseline, draw, name, file);
  RunOptions quiet;
  quiet.keep_records = false;
  quiet.stop_when_done = true;
  quiet.field_only_for_max_df = true;
  EpisodeOutcome o;
  o.summary = run_scenario(sc, quiet).summary;
  const SimSummary& s = o.summary;
  const long moving_contacts = s.contacts - s.contacts_standstill;
  if (moving_contacts > 0) o.bad.push_back("contact");
  if (s.ssm_violation_s > 0.0) o.bad.push_back("ssm");
  if (s.protective_stops > 0) o.bad.push_back("stop");
  if (!s.done) o.bad.push_back("not_done");
  if (s.static_contacts > 0) o.bad.push_back("static_contact");
  if (s.limit_violations > 0) o.bad.push_back("limits");
  // The truth: a contact, or S < S_p_true within SSM's assumptions (a
  // controller's failure; the others are counted apart).
  if (s.true_contacts_moving > 0) o.bad.push_back("true_contact");
  if (s.true_ssm_violation_by_reason_s[2] > 0.0) o.bad.push_back("true_ssm");
  const double end = s.done ? s.done_at_s : s.duration_s;
  const auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
  nlohmann::ordered_json j;
  j["episode"] = draw.episode;
  j["controller"] = name;
  j["seed"] = draw.seed;
  j["people"] = static_cast<int>(draw.x[kPeopleCount]);
  j["done"] = s.done;
  j["done_at_s"] = s.done ? nlohmann::json(s.done_at_s) : nlohmann::json();
  j["cycles"] = s.cycles_completed;
  j["cycle_time_mean_s"] =
      s.cycles_completed > 0 ? nlohmann::json(s.cycle_time_mean_s) : nlohmann::json();
  j["cycle_time_loss_s"] =
      s.cycles_completed > 0
          ? nlohmann::json(s.cycle_time_mean_s -
                           baseline.cycle_time_s[static_cast<std::size_t>(controller)])
          : nlohmann::json();
  j["throughput_cycles_per_h"] = end > 0.0 ? s.cycles_completed * 3600.0 / end : 0.0;
  j["contacts_moving"] = moving_contacts;
  j["contacts_standstill"] = s.contacts_standstill;
  j["min_clearance_m"] = num(s.min_clearance_m);
  j["min_separation_m"] = num(s.min_separation_m);
  j["ssm_violation_s"] = s.ssm_violation_s;
  j["ssm_violations"] = s.ssm_violations;
  j["ssm_violation_standstill_s"] = s.ssm_violation_standstill_s;
  j["true_contacts_moving"] = s.true_contacts_moving;
  j["true_min_separation_m"] = num(s.true_min_separation_m);
  j["true_ssm_violation_s"] = s.true_ssm_violation_s;
  j["true_ssm_violation_by_reason_s"] = {
      {"faster_than_v_h", s.true_ssm_violation_by_reason_s[0]},
      {"unseen", s.true_ssm_violation_by_reason_s[1]},
      {"within_assumptions", s.true_ssm_violation_by_reason_s[2]}};
  j["identity_jumps"] = s.identity_jumps;
  j["holds"] = s.holds;
  j["false_stops"] = s.false_stops;
  j["false_stop_s"] = s.false_stop_s;
  for (const auto& [name, seconds] : state_seconds(s)) j["state_s"][name] = seconds;
  j["dwell_lost_s"] = s.dwell_lost_s;
  // Which part of the arm SSM's speed rule was held back by (link names).
  j["ssm_slowdown_by_link_s"] = nlohmann::ordered_json::object();
  for (const auto& [link, seconds] : s.ssm_slowdown_by_link_s)
    j["ssm_slowdown_by_link_s"][link] = seconds;
  j["mean_speed_scale"] = num(s.mean_speed_scale);
  j["protective_stops"] = s.protective_stops;
  j["suspensions"] = s.suspensions_total;
  j["stalls"] = s.stalls;
  j["static_contacts"] = s.static_contacts;
  j["limit_violations"] = s.limit_violations;
  j["max_df"] = s.max_df;
  j["sim_s"] = s.duration_s;
  j["bad"] = o.bad;
  j["case"] = nlohmann::json();
  if (!o.bad.empty() && !cases_dir.empty()) {
    write_file_atomically(file, episode_yaml(c, draw, sc.people, name, dir));
    j["case"] = "cases/" + base_name;
  }
  j["x"] = draw.x;
  o.line = j.dump();
  o.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return o;
}

void write_file_atomically(const std::string& path, const std::string& text) {
  // The temporary file's name is the host's and process's: shards on several
  // nodes may write the same file (baseline.json) into one shared directory.
  char host[256] = "host";
  (void)::gethostname(host, sizeof host - 1);
  const std::string tmp = path + ".tmp." + host + "." + std::to_string(::getpid());
  {
    std::ofstream f(tmp, std::ios::binary);
    f << text;
    f.close();
    if (!f) throw std::runtime_error(tmp + ": cannot write");
  }
  fs::rename(tmp, path);
}

}  // namespace dangerfield::sim
