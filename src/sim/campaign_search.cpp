// The worst case, searched (docs/campaigns.md, "The worst case"): NLopt's
// controlled random search with local mutation (CRS2-LM; Kaelo and Ali 2006)
// or its improved stochastic ranking evolution strategy (ISRES; Runarsson
// and Yao 2005) over the campaign's box, an episode per evaluation.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <nlopt.hpp>

#include "dangerfield/sim/campaign.hpp"
#include "sim/campaign_detail.hpp"

namespace dangerfield::sim {
namespace {

namespace fs = std::filesystem;

nlopt::algorithm algorithm_of(const std::string& name) {
  if (name == "crs2") return nlopt::GN_CRS2_LM;
  if (name == "isres") return nlopt::GN_ISRES;
  throw Error("--algorithm", "crs2 or isres, got '" + name + "'");
}

}  // namespace

const char* to_string(SearchObjective o) {
  return o == SearchObjective::kWorstSeparation ? "worst_separation" : "worst_ssm_violation";
}

bool search_objective_from_string(const std::string& name, SearchObjective& out) {
  if (name == "worst_separation")
    out = SearchObjective::kWorstSeparation;
  else if (name == "worst_ssm_violation")
    out = SearchObjective::kWorstSsmViolation;
  else
    return false;
  return true;
}

double search_value(SearchObjective o, const SimSummary& s) {
  if (o == SearchObjective::kWorstSsmViolation) return -s.ssm_violation_s;
  // Nobody seen (+inf): as far as the box allows; kept finite for the optimiser.
  return std::isfinite(s.min_separation_m) ? s.min_separation_m : 1e3;
}

std::pair<std::vector<double>, double> minimise_in_box(
    const std::function<double(const std::vector<double>&)>& f, const std::vector<double>& lower,
    const std::vector<double>& upper, long budget, const std::string& algorithm,
    std::uint64_t seed) {
  if (lower.size() != upper.size() || lower.empty())
    throw Error("search", "a box of at least one dimension");
  if (budget < 1 || budget > 10'000'000) throw Error("--budget", "1 to 10^7 evaluations");
  // The dimensions with room; the others stay at their value.
  std::vector<std::size_t> free;
  for (std::size_t i = 0; i < lower.size(); ++i)
    if (upper[i] > lower[i]) free.push_back(i);
  std::vector<double> x = lower;
  std::pair<std::vector<double>, double> best{x, std::numeric_limits<double>::infinity()};
  long evaluations = 0;
  const auto evaluate = [&](const std::vector<double>& y) {
    if (evaluations >= budget) throw nlopt::forced_stop();  // the budget is a hard one
    for (std::size_t k = 0; k < free.size(); ++k) x[free[k]] = y[k];
    const double v = f(x);
    ++evaluations;
    if (v < best.second) best = {x, v};
    return v;
  };
  if (free.empty()) {
    evaluate({});
    return best;
  }
  const auto n = static_cast<unsigned>(free.size());
  nlopt::srand(seed);
  nlopt::opt opt(algorithm_of(algorithm), n);
  std::vector<double> lo(n), hi(n), start(n);
  for (unsigned k = 0; k < n; ++k) {
    lo[k] = lower[free[k]];
    hi[k] = upper[free[k]];
    start[k] = 0.5 * (lo[k] + hi[k]);
  }
  opt.set_lower_bounds(lo);
  opt.set_upper_bounds(hi);
  // A population the budget can afford: CRS2's default, 10 (n + 1), is a
  // random sample of its own for a budget of a few hundred.
  opt.set_population(static_cast<unsigned>(
      std::clamp<long>(budget / 10, static_cast<long>(n) + 1, 10L * (static_cast<long>(n) + 1))));
  opt.set_maxeval(static_cast<int>(budget));
  struct Ctx {
    const decltype(evaluate)* f;
  } ctx{&evaluate};
  opt.set_min_objective(
      [](unsigned m, const double* y, double*, void* data) {
        return (*static_cast<Ctx*>(data)->f)(std::vector<double>(y, y + m));
      },
      &ctx);
  double value = 0.0;
  try {
    (void)opt.optimize(start, value);
  } catch (const nlopt::roundoff_limited&) {
  } catch (const nlopt::forced_stop&) {
  }
  return best;
}

SearchResult search_worst(const Campaign& c, const CampaignBaseline& b, const SearchOptions& o) {
  if (o.controller < 0 || o.controller >= static_cast<int>(c.controllers.size()))
    throw Error("--controller", "one of the campaign's controllers");
  const std::string& name = c.controllers[static_cast<std::size_t>(o.controller)];
  std::vector<double> lower(static_cast<std::size_t>(c.dimension())), upper(lower.size());
  for (int slot = 0; slot < c.dimension(); ++slot) {
    const int param = c.param_of_slot(slot);
    const Distribution& d = c.dist[static_cast<std::size_t>(param)];
    lower[static_cast<std::size_t>(slot)] = d.lower();
    upper[static_cast<std::size_t>(slot)] = d.upper();
  }
  std::FILE* log = nullptr;
  const std::string stem = std::string("search-") + to_string(o.objective) + "-" + name;
  if (!o.out_dir.empty()) {
    fs::create_directories(fs::path(o.out_dir) / "cases");
    const std::string path = (fs::path(o.out_dir) / (stem + ".jsonl")).string();
    log = std::fopen(path.c_str(), "w");
    if (log == nullptr) throw std::runtime_error(path + ": cannot write");
  }
  SearchResult r;
  r.best = std::numeric_limits<double>::infinity();
  // Every evaluation: the same trackers' seed (the search moves the people, not the noise).
  EpisodeDraw draw;
  draw.seed = static_cast<std::uint32_t>(o.seed & 0x7fffffffU);
  const auto f = [&](const std::vector<double>& x) {
    draw.x = snap_draw(c, x);
    draw.episode = r.evaluations;
    const EpisodeOutcome out = run_episode(c, b, draw, o.controller, "");
    const double v = search_value(o.objective, out.summary);
    nlohmann::ordered_json j = nlohmann::ordered_json::parse(out.line);
    j["search"] = to_string(o.objective);
    j["value"] = v;
    const std::string line = j.dump();
    if (log != nullptr) {
      std::fprintf(log, "%s\n", line.c_str());
      std::fflush(log);
    }
    ++r.evaluations;
    if (v < r.best) {
      r.best = v;
      r.best_x = draw.x;
      r.best_line = line;
    }
    if (o.progress) o.progress(r.evaluations, r.best);
    return v;
  };
  (void)minimise_in_box(f, lower, upper, o.budget, o.algorithm, o.seed);
  if (log != nullptr) std::fclose(log);
  if (!o.out_dir.empty() && !r.best_x.empty()) {
    const std::string cases = (fs::path(o.out_dir) / "cases").string();
    EpisodeDraw best;
    best.seed = draw.seed;
    best.x = r.best_x;
    best.episode = 0;
    r.best_case = "cases/" + stem + "-best.yaml";
    write_file_atomically((fs::path(o.out_dir) / r.best_case).string(),
                          episode_scenario_yaml(c, b, best, name, cases));
  }
  return r;
}

}  // namespace dangerfield::sim
