// Gains tuned by the campaign (docs/campaigns.md, "Tuning"): NLopt over a box
// of the base scenario's numbers, each evaluation paired episodes of the tuned
// controller and `ssm` run in worker processes, the objective the mean paired
// throughput relative to `ssm` under the safety constraints; the best point
// and the start checked on another seed's draws.
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <thread>

#include "dangerfield/sim/campaign.hpp"
#include "io/yaml_map.hpp"
#include "sim/campaign_detail.hpp"

namespace dangerfield::sim {
namespace {

namespace fs = std::filesystem;
using nlohmann::ordered_json;

// A tunable number: its key, where it lives, whether `ssm` sees it.
struct Tunable {
  const char* key;
  double (*value)(const Scenario&);  // its value in a parsed scenario
  bool path_controllers;             // the path controllers use it too: ssm is run again
};
const Tunable kTunables[] = {
    {"supervisor.df_sup", [](const Scenario& s) { return s.supervisor.df_sup; }, false},
    {"supervisor.df_inf", [](const Scenario& s) { return s.supervisor.df_inf; }, false},
    {"supervisor.min_suspension_s", [](const Scenario& s) { return s.supervisor.min_suspension_s; },
     false},
    {"supervisor.gamma_ramp_s", [](const Scenario& s) { return s.supervisor.gamma_ramp_s; }, true},
    {"generator.k_p", [](const Scenario& s) { return s.generator.gains.k_p; }, false},
    {"generator.k_o", [](const Scenario& s) { return s.generator.gains.k_o; }, false},
    {"generator.k_d", [](const Scenario& s) { return s.generator.gains.k_d; }, false},
    {"generator.alpha", [](const Scenario& s) { return s.generator.gains.alpha; }, false},
    {"generator.alpha_gradient", [](const Scenario& s) { return s.generator.gains.alpha_gradient; },
     false},
    {"generator.static_band_m", [](const Scenario& s) { return s.generator.gains.static_band_m; },
     false},
    {"generator.beta", [](const Scenario& s) { return s.generator.gains.beta; }, false},
    {"generator.beta_speed", [](const Scenario& s) { return s.generator.gains.beta_speed; }, false},
    {"generator.max_brake", [](const Scenario& s) { return s.generator.gains.max_brake; }, false},
    {"generator.guard_alpha", [](const Scenario& s) { return s.generator.gains.guard_alpha; },
     false},
    {"generator.guard_beta", [](const Scenario& s) { return s.generator.gains.guard_beta; }, false},
    {"ssm.guard_margin_m", [](const Scenario& s) { return s.generator.ssm.guard_margin_m; }, true},
};

const Tunable& tunable(const std::string& key) {
  for (const Tunable& t : kTunables)
    if (key == t.key) return t;
  std::string keys;
  for (const Tunable& t : kTunables) keys += std::string(keys.empty() ? "" : ", ") + t.key;
  throw Error("--tune", "one of " + keys + "; got '" + key + "'");
}

int controller_index(const Campaign& c, const std::string& name) {
  const auto it = std::find(c.controllers.begin(), c.controllers.end(), name);
  if (it == c.controllers.end())
    throw Error("--tune", "a campaign whose controllers include " + name + " (it has " +
                              std::to_string(c.controllers.size()) + ", not that one)");
  return static_cast<int>(it - c.controllers.begin());
}

// One paired episode's numbers, as the campaign's lines give them.
struct PairedRun {
  double tuned_thr = 0.0, ssm_thr = 0.0, contacts = 0.0, violation_s = 0.0;
};
constexpr int kRunDoubles = 5;  // episode index, then PairedRun

bool read_all(int fd, void* data, std::size_t n) {
  auto* p = static_cast<char*>(data);
  while (n > 0) {
    const ssize_t r = ::read(fd, p, n);
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) return false;
    p += r;
    n -= static_cast<std::size_t>(r);
  }
  return true;
}

// Episodes [0, n) of the campaign's draws, the tuned controller (and ssm
// unless its throughputs are given) in `jobs` worker processes.
std::vector<PairedRun> run_paired(const Campaign& c, const CampaignBaseline& b, long n, int tuned,
                                  int ssm, const std::vector<double>* ssm_thr, int jobs) {
  jobs = static_cast<int>(std::clamp<long>(jobs, 1, n));
  struct Child {
    pid_t pid;
    int from;
  };
  std::vector<Child> children;
  for (int w = 0; w < jobs; ++w) {
    int fds[2];
    if (::pipe(fds) != 0)
      throw std::runtime_error(std::string("tune: pipe: ") + std::strerror(errno));
    const pid_t pid = fork_worker("tune");
    if (pid == 0) {
      ::close(fds[0]);
      for (const Child& ch : children) ::close(ch.from);
      for (long k = w; k < n; k += jobs) {
        double row[kRunDoubles] = {static_cast<double>(k), NAN, NAN, NAN, NAN};
        try {
          const EpisodeDraw d = draw_episode(c, k);
          const auto line = [&](int ctrl) {
            return nlohmann::json::parse(run_episode(c, b, d, ctrl, "").line);
          };
          const nlohmann::json t = line(tuned);
          row[1] = t.value("throughput_cycles_per_h", NAN);
          row[2] = ssm_thr != nullptr ? (*ssm_thr)[static_cast<std::size_t>(k)]
                                      : line(ssm).value("throughput_cycles_per_h", NAN);
          row[3] = t.value("contacts_moving", NAN);
          row[4] = t.value("ssm_violation_s", NAN);
        } catch (const std::exception&) {
        }
        if (!write_all(fds[1], row, sizeof row)) ::_exit(4);
      }
      ::_exit(0);
    }
    ::close(fds[1]);
    children.push_back({pid, fds[0]});
  }
  std::vector<PairedRun> runs(static_cast<std::size_t>(n));
  std::vector<bool> seen(runs.size(), false);
  bool broken = false;
  for (int w = 0; w < jobs; ++w) {
    for (long k = w; k < n && !broken; k += jobs) {
      double row[kRunDoubles];
      if (!read_all(children[static_cast<std::size_t>(w)].from, row, sizeof row) || row[0] != k) {
        broken = true;
        break;
      }
      runs[static_cast<std::size_t>(k)] = {row[1], row[2], row[3], row[4]};
      seen[static_cast<std::size_t>(k)] = true;
    }
  }
  for (const Child& ch : children) {
    ::close(ch.from);
    int status = 0;
    ::waitpid(ch.pid, &status, 0);
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) broken = true;
  }
  if (broken) throw std::runtime_error("tune: a worker process ended before its episodes");
  for (std::size_t k = 0; k < runs.size(); ++k) {
    const PairedRun& r = runs[k];
    if (!std::isfinite(r.tuned_thr) || !std::isfinite(r.ssm_thr) || !std::isfinite(r.contacts) ||
        !std::isfinite(r.violation_s))
      throw std::runtime_error("tune: episode " + std::to_string(k) + " did not run");
  }
  return runs;
}

// The paired summary, as campaign.json's paired_vs_ssm.throughput_relative.
TunePaired summarise(const std::vector<PairedRun>& runs) {
  TunePaired p;
  p.episodes = static_cast<long>(runs.size());
  std::vector<double> d;
  double base = 0.0;
  for (const PairedRun& r : runs) {
    d.push_back(r.tuned_thr - r.ssm_thr);
    base += r.ssm_thr;
    if (r.contacts > 0) ++p.contact_episodes;
    if (r.violation_s > 0) ++p.violation_episodes;
    p.violation_s += r.violation_s;
  }
  // As campaign.json's paired_vs_ssm: the differences' mean and interval over ssm's mean.
  const MeanCi dt = mean_ci(d);
  const double mean_base = base / static_cast<double>(runs.size());
  p.relative = dt.mean / mean_base;
  p.ci_lo = (dt.mean - dt.half) / mean_base;
  p.ci_hi = (dt.mean + dt.half) / mean_base;
  return p;
}

ordered_json paired_json(const TunePaired& p) {
  ordered_json j;
  j["episodes"] = p.episodes;
  j["throughput_relative"] = {{"mean", p.relative}, {"ci95", {p.ci_lo, p.ci_hi}}};
  j["episodes_with_contact_moving"] = p.contact_episodes;
  j["episodes_with_ssm_violation"] = p.violation_episodes;
  j["ssm_violation_s"] = p.violation_s;
  j["feasible"] = p.feasible();
  return j;
}

ordered_json values_json(const std::vector<TuneParam>& params, const std::vector<double>& x) {
  ordered_json j = ordered_json::object();
  for (std::size_t i = 0; i < params.size(); ++i) j[params[i].key] = x[i];
  return j;
}

}  // namespace

std::vector<std::string> tune_keys() {
  std::vector<std::string> keys;
  for (const Tunable& t : kTunables) keys.emplace_back(t.key);
  return keys;
}

double tuned_value(const Scenario& scenario, const std::string& key) {
  return tunable(key).value(scenario);
}

std::string set_tuned_text(const std::string& text, const std::string& file, const std::string& key,
                           double value) {
  (void)tunable(key);
  return set_scenario_key(text, file, key, shortest(value));
}

TuneParam parse_tune_param(const std::string& spec) {
  const std::size_t eq = spec.find('='), colon = spec.find(':', eq == std::string::npos ? 0 : eq);
  if (eq == std::string::npos || colon == std::string::npos || eq == 0)
    throw Error("--tune", "KEY=LO:HI (e.g. generator.guard_beta=0:10), got '" + spec + "'");
  TuneParam p;
  p.key = spec.substr(0, eq);
  (void)tunable(p.key);
  const auto number = [&](const std::string& text, const char* what) {
    std::size_t used = 0;
    double v = NAN;
    try {
      v = std::stod(text, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != text.size() || text.empty() || !std::isfinite(v))
      throw Error("--tune", std::string("a finite number as ") + what + " in '" + spec + "'");
    return v;
  };
  p.lo = number(spec.substr(eq + 1, colon - eq - 1), "LO");
  p.hi = number(spec.substr(colon + 1), "HI");
  if (p.lo > p.hi) throw Error("--tune", "LO <= HI in '" + spec + "'");
  return p;
}

namespace {

void validate(const TuneOptions& o) {
  if (o.params.empty()) throw Error("--tune", "at least one KEY=LO:HI");
  if (o.budget < 1 || o.budget > 100000) throw Error("--budget", "1 to 10^5 evaluations");
  if (o.episodes < 2 || o.episodes > 1000000)
    throw Error("--tune-episodes", "2 to 10^6 paired episodes per evaluation");
  if (o.check_episodes < 2 || o.check_episodes > 1000000)
    throw Error("--check-episodes", "2 to 10^6 paired episodes");
  if (o.train_seed == o.check_seed)
    throw Error("--check-seed",
                "a seed other than the training seed (" + std::to_string(o.train_seed) + ")");
}

// tune.json: the search's settings, the start and the best on both seeds.
std::string tune_json(const Campaign& campaign, const TuneOptions& o, const TuneResult& r) {
  ordered_json j;
  j["campaign"] = campaign.name;
  j["campaign_file"] = campaign.file;
  j["controller"] = o.controller;
  j["objective"] = "throughput";
  ordered_json box = ordered_json::object();
  for (const TuneParam& p : o.params) box[p.key] = {p.lo, p.hi};
  j["box"] = box;
  j["budget"] = o.budget;
  j["evaluations"] = r.evaluations;
  j["algorithm"] = o.algorithm;
  j["optimiser_seed"] = o.optimiser_seed;
  j["train_seed"] = o.train_seed;
  j["train_episodes"] = o.episodes;
  j["check_seed"] = o.check_seed;
  j["check_episodes"] = o.check_episodes;
  j["found"] = r.found;
  j["start"] = {{"values", values_json(o.params, r.start)},
                {"train", paired_json(r.train_start)},
                {"check", paired_json(r.check_start)}};
  j["best"] = {{"values", values_json(o.params, r.best)},
               {"train", paired_json(r.train_best)},
               {"check", paired_json(r.check_best)}};
  return j.dump(2) + "\n";
}

}  // namespace

TuneResult tune_campaign(const Campaign& campaign, const TuneOptions& o) {
  validate(o);
  const int tuned = controller_index(campaign, o.controller);
  const int ssm = controller_index(campaign, "ssm");
  if (tuned == ssm) throw Error("--controller", "a controller other than ssm to tune against it");
  bool path_too = false;
  for (const TuneParam& p : o.params) path_too = path_too || tunable(p.key).path_controllers;
  const int jobs =
      o.jobs > 0 ? o.jobs : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const CampaignBaseline baseline = run_baseline(campaign);

  TuneResult r;
  std::vector<double> lower, upper;
  for (const TuneParam& p : o.params) {
    r.start.push_back(tuned_value(campaign.base, p.key));
    lower.push_back(p.lo);
    upper.push_back(p.hi);
  }
  // The campaign at x on a seed (its episodes are built from the scenario's
  // text); Error if the values are invalid together.
  const auto at = [&](const std::vector<double>& x, std::uint64_t seed) {
    Campaign c = campaign;
    c.seed = seed;
    for (std::size_t i = 0; i < x.size(); ++i)
      c.scenario_text = set_tuned_text(c.scenario_text, c.scenario_file, o.params[i].key, x[i]);
    c.base = parse_scenario(c.scenario_text, c.scenario_file, c.base);
    for (std::size_t i = 0; i < x.size(); ++i)
      if (tuned_value(c.base, o.params[i].key) != x[i])
        throw std::logic_error("tune: " + o.params[i].key + " did not reach the scenario");
    return c;
  };
  // ssm's throughputs do not change with the field's numbers: run once per seed.
  std::vector<double> ssm_train, ssm_check;
  const auto paired = [&](const std::vector<double>& x, std::uint64_t seed, long n,
                          std::vector<double>& ssm_cache) {
    const Campaign c = at(x, seed);
    const bool cached = !path_too && static_cast<long>(ssm_cache.size()) == n;
    const std::vector<PairedRun> runs =
        run_paired(c, baseline, n, tuned, ssm, cached ? &ssm_cache : nullptr, jobs);
    if (!path_too && !cached) {
      ssm_cache.clear();
      for (const PairedRun& pr : runs) ssm_cache.push_back(pr.ssm_thr);
    }
    return summarise(runs);
  };

  std::ofstream log;
  if (!o.out_dir.empty()) {
    fs::create_directories(o.out_dir);
    const std::string path = (fs::path(o.out_dir) / "tune.jsonl").string();
    log.open(path);
    if (!log) throw std::runtime_error(path + ": cannot write");
  }

  r.train_start = paired(r.start, o.train_seed, o.episodes, ssm_train);
  r.best = r.start;
  r.train_best = r.train_start;
  r.found = r.train_start.feasible();
  double best_value = r.found ? -r.train_start.relative : std::numeric_limits<double>::infinity();
  // Minimised: -relative where every episode is safe; 1 + the unsafe episodes
  // (worse than any safe point) or 1e3 for values invalid together.
  const auto f = [&](const std::vector<double>& x) {
    ordered_json j;
    j["evaluation"] = r.evaluations;
    j["values"] = values_json(o.params, x);
    double value = 1e3;
    try {
      const TunePaired p = paired(x, o.train_seed, o.episodes, ssm_train);
      j["train"] = paired_json(p);
      value = p.feasible() ? -p.relative
                           : 1.0 + static_cast<double>(p.contact_episodes + p.violation_episodes);
      if (p.feasible() && value < best_value) {
        best_value = value;
        r.best = x;
        r.train_best = p;
        r.found = true;
      }
    } catch (const Error& e) {
      j["error"] = e.what();
    }
    j["value"] = value;
    ++r.evaluations;
    if (log.is_open()) log << j.dump() << std::endl;  // each line whole as it is made
    if (o.progress) o.progress(r.evaluations, r.found ? -best_value : NAN);
    return value;
  };
  (void)minimise_in_box(f, lower, upper, o.budget, o.algorithm, o.optimiser_seed);

  // The check: the start and the best on the other seed's draws.
  r.check_start = paired(r.start, o.check_seed, o.check_episodes, ssm_check);
  r.check_best = r.best == r.start ? r.check_start  // nothing better: the same runs
                                   : paired(r.best, o.check_seed, o.check_episodes, ssm_check);

  r.json = tune_json(campaign, o, r);
  if (!o.out_dir.empty())
    write_file_atomically((fs::path(o.out_dir) / "tune.json").string(), r.json);
  return r;
}

}  // namespace dangerfield::sim
