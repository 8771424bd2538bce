#include "campaign_command.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "dangerfield/sim/campaign.hpp"

namespace dangerfield::app {
namespace {

std::string duration_text(double s) {
  char b[64];
  if (!std::isfinite(s) || s < 0) return "?";
  if (s < 120)
    std::snprintf(b, sizeof b, "%.0f s", s);
  else if (s < 7200)
    std::snprintf(b, sizeof b, "%.0f min", s / 60);
  else
    std::snprintf(b, sizeof b, "%.1f h", s / 3600);
  return b;
}

// The progress line: runs done, their rate, the simulator's speed per
// worker, and each controller's bad outcomes so far. On a terminal it is
// redrawn in place; otherwise a line every 30 s and at the end.
std::function<void(const sim::CampaignProgress&)> progress_printer(bool quiet) {
  const bool tty = isatty(fileno(stderr)) != 0;
  return [tty, quiet, last = -1e9](const sim::CampaignProgress& p) mutable {
    if (quiet) return;
    const bool end = p.done == p.total;
    if (!tty && !end && p.elapsed_s - last < 30.0) return;
    if (tty && !end && p.elapsed_s - last < 0.5) return;
    last = p.elapsed_s;
    const long made = p.done - p.resumed;
    const double rate = p.elapsed_s > 0 ? static_cast<double>(made) / p.elapsed_s : 0.0;
    std::string bad;
    for (std::size_t i = 0; i < p.controllers.size(); ++i) {
      const auto& b = p.bad[i];
      char s[160];
      std::snprintf(s, sizeof s, "%s%s %ld/%ld/%ld/%ld", i ? ", " : "", p.controllers[i].c_str(),
                    b[0], b[1], b[2], b[3]);
      bad += s;
    }
    char line[1024];
    std::snprintf(line, sizeof line,
                  "campaign: %ld/%ld runs (%.1f %%), %.2f runs/s on %d workers, %.0fx real time "
                  "per worker, %s left | bad (contact/ssm/stop/not done): %s",
                  p.done, p.total, p.total ? 100.0 * p.done / p.total : 100.0, rate, p.jobs,
                  p.busy_s > 0 ? p.sim_s / p.busy_s : 0.0,
                  rate > 0 ? duration_text((p.total - p.done) / rate).c_str() : "?", bad.c_str());
    if (tty)
      std::fprintf(stderr, "\r\033[K%s%s", line, end ? "\n" : "");
    else
      std::fprintf(stderr, "%s\n", line);
  };
}

// "I/K".
void parse_shard(const std::string& text, int& index, int& count) {
  if (text.empty()) return;
  char tail = 0;
  if (std::sscanf(text.c_str(), "%d/%d%c", &index, &count, &tail) != 2 || count < 1 ||
      count > 100000 || index < 0 || index >= count)
    throw Error("--shard", "I/K with 0 <= I < K <= 100000 (e.g. 3/16), got '" + text + "'");
}

}  // namespace

CampaignCommand::CampaignCommand(CLI::App& app) {
  cmd_ = app.add_subcommand(
      "campaign",
      "Run a campaign: many episodes of a cell over sampled people and trackers, every "
      "controller on the same people, in worker processes (docs/campaigns.md)");
  cmd_->add_option("campaign", file_, "Campaign YAML (campaigns/machine_tending.yaml)");
  cmd_->add_option("--out", out_, "Results directory (resumed if it holds this campaign)");
  cmd_->add_option("--jobs", jobs_, "Worker processes (default: every core)")
      ->check(CLI::Range(0, 1024));
  cmd_->add_option("--shard", shard_,
                   "Run only episodes k with k % K == I, into DIR/parts/ (Slurm array tasks)");
  cmd_->add_option("--report", report_, "Rebuild DIR's campaign.json and report.html and stop");
  cmd_->add_option("--collect", collect_,
                   "Merge DIR/parts/*.jsonl into DIR/episodes.jsonl, then build the report");
  cmd_->add_flag("--quiet", quiet_, "No progress line");
  cmd_->add_option("--search", search_,
                   "Search the worst people instead of sampling: worst_separation or "
                   "worst_ssm_violation (NLopt over the distributions' box)")
      ->check(CLI::IsMember({"worst_separation", "worst_ssm_violation"}));
  cmd_->add_option("--set", set_,
                   "Set a key of the base scenario (KEY=VALUE, repeatable; e.g. "
                   "generator.guard_alpha=0): the same people on a variant of the cell");
  cmd_->add_option("--tune", tune_,
                   "Tune a number of the base scenario in [LO, HI] (KEY=LO:HI, repeatable; e.g. "
                   "generator.guard_beta=0:10): NLopt maximises the objective against ssm "
                   "(docs/campaigns.md, \"Tuning\")");
  cmd_->add_option("--objective", objective_,
                   "--tune's objective: throughput (mean paired throughput relative to ssm, "
                   "with 0 contacts while moving and 0 s of S < S_p)")
      ->check(CLI::IsMember({"throughput"}));
  cmd_->add_option("--tune-episodes", tune_episodes_, "--tune: paired episodes per evaluation")
      ->check(CLI::Range(2L, 1000000L))
      ->capture_default_str();
  cmd_->add_option("--check-episodes", check_episodes_,
                   "--tune: paired episodes of the check on the check seed")
      ->check(CLI::Range(2L, 1000000L))
      ->capture_default_str();
  cmd_->add_option("--train-seed", train_seed_,
                   "--tune: the campaign seed of the training draws (default: the campaign's)");
  cmd_->add_option("--check-seed", check_seed_,
                   "--tune: the campaign seed of the check's draws (default: the training "
                   "seed + 1)");
  cmd_->add_option("--budget", budget_, "The search's episodes, or --tune's evaluations")
      ->check(CLI::Range(1L, 10000000L))
      ->capture_default_str();
  cmd_->add_option("--controller", controller_,
                   "The searched controller (default: the campaign's first), or the tuned one "
                   "(default: danger_field+ssm)");
  cmd_->add_option("--algorithm", algorithm_, "crs2 (CRS2-LM) or isres (ISRES)")
      ->check(CLI::IsMember({"crs2", "isres"}))
      ->capture_default_str();
  cmd_->add_option("--search-seed", search_seed_, "The optimiser's and the trackers' seed")
      ->capture_default_str();
  cmd_->add_flag("--slurm", slurm_,
                 "Write DIR/slurm/campaign.sbatch (a job array, a shard per task) and submit it "
                 "with sbatch; then --collect DIR");
  cmd_->add_option("--array-size", array_size_,
                   "Slurm array tasks (default: one per 250 episodes, at most 1000)")
      ->check(CLI::Range(1, 100000));
  cmd_->add_option("--partition", partition_, "Slurm partition (default: the cluster's)");
  cmd_->add_option("--cpus-per-task", cpus_per_task_, "Worker processes per array task")
      ->check(CLI::Range(1, 1024))
      ->capture_default_str();
  cmd_->add_option("--time", time_, "Slurm time limit per task (sbatch --time, e.g. 2:00:00)");
  cmd_->add_flag("--wait", wait_, "Wait for the array to finish (sbatch --wait), then collect");
}

// Runs a program (no shell) and returns its exit status and standard output.
static std::pair<int, std::string> run_program(const std::vector<std::string>& argv) {
  int fds[2];
  if (::pipe(fds) != 0) throw std::runtime_error("pipe failed");
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error("fork failed");
  if (pid == 0) {
    ::dup2(fds[1], 1);
    ::close(fds[0]);
    ::close(fds[1]);
    std::vector<char*> args;
    for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    ::execvp(args[0], args.data());
    std::fprintf(stderr, "error: cannot run %s: %s\n", args[0], std::strerror(errno));
    ::_exit(127);
  }
  ::close(fds[1]);
  std::string out;
  char buf[256];
  for (ssize_t n; (n = ::read(fds[0], buf, sizeof buf)) != 0;) {
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) break;
    out.append(buf, static_cast<std::size_t>(n));
  }
  ::close(fds[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status), out};
}

int CampaignCommand::slurm() const {
  const sim::Campaign campaign = load();
  sim::SlurmOptions o;
  o.out_dir = out_;
  o.program = std::filesystem::read_symlink("/proc/self/exe").string();
  if (const char* d = std::getenv("DANGERFIELD_DATA_DIR"); d != nullptr && *d != 0)
    o.data_dir = std::filesystem::absolute(d).string();
  o.array_size = array_size_ > 0
                     ? array_size_
                     : static_cast<int>(std::clamp(campaign.episodes / 250 + 1, 1L, 1000L));
  o.array_size = static_cast<int>(std::min<long>(o.array_size, campaign.episodes));
  o.cpus_per_task = cpus_per_task_;
  o.partition = partition_;
  o.time_limit = time_;
  sim::prepare_campaign_dir(campaign, out_);
  std::filesystem::create_directories(out_ + "/slurm");
  const std::string script = out_ + "/slurm/campaign.sbatch";
  {
    std::ofstream f(script);
    f << sim::slurm_script(campaign, o);
    if (!f) throw std::runtime_error(script + ": cannot write");
  }
  std::printf("wrote %s: %d array tasks of %d worker%s\n", script.c_str(), o.array_size,
              o.cpus_per_task, o.cpus_per_task == 1 ? "" : "s");
  std::fflush(stdout);
  std::vector<std::string> argv = {"sbatch", "--parsable"};
  if (wait_) argv.push_back("--wait");
  argv.push_back(script);
  auto [rc, answer] = run_program(argv);
  while (!answer.empty() && (answer.back() == '\n' || answer.back() == '\r')) answer.pop_back();
  if (rc != 0)
    throw std::runtime_error("sbatch " + script + " failed (status " + std::to_string(rc) +
                             (answer.empty() ? "" : ": " + answer) +
                             "); is Slurm installed, and SLURM_CONF set? docs/campaigns.md");
  std::printf("submitted job %s; its tasks' logs: %s/slurm/task-*.log\n", answer.c_str(),
              out_.c_str());
  if (!wait_) {
    std::printf("when it is done: dangerfield campaign --collect %s\n", out_.c_str());
    return 0;
  }
  const long n = sim::collect_campaign(out_);
  sim::write_campaign_report(out_);
  std::printf("merged %ld runs into %s/episodes.jsonl; wrote campaign.json and report.html\n", n,
              out_.c_str());
  return 0;
}

int CampaignCommand::search() const {
  const sim::Campaign campaign = load();
  sim::SearchOptions o;
  sim::search_objective_from_string(search_, o.objective);
  o.budget = budget_;
  o.algorithm = algorithm_;
  o.seed = search_seed_;
  o.out_dir = out_;
  if (!controller_.empty()) {
    const auto it =
        std::find(campaign.controllers.begin(), campaign.controllers.end(), controller_);
    if (it == campaign.controllers.end())
      throw Error("--controller", "one of the campaign's controllers, got '" + controller_ + "'");
    o.controller = static_cast<int>(it - campaign.controllers.begin());
  }
  const std::string& name = campaign.controllers[static_cast<std::size_t>(o.controller)];
  const bool tty = isatty(fileno(stderr)) != 0;
  o.progress = [&, last = 0L](long n, double best) mutable {
    if (quiet_ || (!tty && n - last < std::max(1L, budget_ / 20) && n != budget_)) return;
    last = n;
    std::fprintf(stderr,
                 tty ? "\r\033[Ksearch: %ld/%ld episodes, worst %s %.4f"
                     : "search: %ld/%ld episodes, worst %s %.4f\n",
                 n, budget_, search_.c_str(), best);
    if (tty && n == budget_) std::fprintf(stderr, "\n");
  };
  std::fprintf(stderr, "search %s of %s in campaign %s: %ld episodes (%s)\n", search_.c_str(),
               name.c_str(), campaign.name.c_str(), budget_, algorithm_.c_str());
  const sim::SearchResult r = sim::search_worst(campaign, sim::run_baseline(campaign), o);
  std::printf("worst found after %ld episodes: %s = %.4f %s; its scenario: %s/%s\n", r.evaluations,
              search_.c_str(),
              o.objective == sim::SearchObjective::kWorstSeparation ? r.best : -r.best,
              o.objective == sim::SearchObjective::kWorstSeparation ? "m" : "s of S < S_p",
              out_.c_str(), r.best_case.c_str());
  if (std::filesystem::exists(out_ + "/episodes.jsonl")) {
    sim::write_campaign_report(out_);
    std::printf("wrote %s/campaign.json and %s/report.html (with the search)\n", out_.c_str(),
                out_.c_str());
  }
  return 0;
}

sim::Campaign CampaignCommand::load() const {
  sim::Campaign campaign = sim::load_campaign(file_);
  sim::apply_settings(campaign, set_);
  return campaign;
}

int CampaignCommand::tune() const {
  if (objective_.empty()) throw Error("--objective", "throughput, with --tune");
  const sim::Campaign campaign = load();
  sim::TuneOptions o;
  for (const std::string& spec : tune_) o.params.push_back(sim::parse_tune_param(spec));
  if (!controller_.empty()) o.controller = controller_;
  o.budget = budget_;
  o.episodes = tune_episodes_;
  o.check_episodes = check_episodes_;
  o.train_seed = train_seed_ > 0 ? train_seed_ : campaign.seed;
  o.check_seed = check_seed_ > 0 ? check_seed_ : o.train_seed + 1;
  o.algorithm = algorithm_;
  o.optimiser_seed = search_seed_;
  o.jobs = jobs_;
  o.out_dir = out_;
  const bool tty = isatty(fileno(stderr)) != 0;
  o.progress = [&](long n, double best) {
    if (quiet_) return;
    std::fprintf(stderr,
                 tty ? "\r\033[Ktune: %ld/%ld evaluations, best %+.2f %% vs ssm"
                     : "tune: %ld/%ld evaluations, best %+.2f %% vs ssm\n",
                 n, budget_, 100.0 * best);
    if (tty && n == budget_) std::fprintf(stderr, "\n");
  };
  std::fprintf(stderr,
               "tune %s against ssm in campaign %s: %ld evaluations of %ld paired episodes "
               "(seed %llu), checked on %ld (seed %llu)\n",
               o.controller.c_str(), campaign.name.c_str(), o.budget, o.episodes,
               static_cast<unsigned long long>(o.train_seed), o.check_episodes,
               static_cast<unsigned long long>(o.check_seed));
  const sim::TuneResult r = sim::tune_campaign(campaign, o);
  const auto row = [](const char* what, const sim::TunePaired& p) {
    std::printf(
        "  %-14s %+.2f %% (%+.2f to %+.2f), %ld episodes, contacts while moving in %ld, "
        "S < S_p while moving in %ld\n",
        what, 100.0 * p.relative, 100.0 * p.ci_lo, 100.0 * p.ci_hi, p.episodes, p.contact_episodes,
        p.violation_episodes);
  };
  std::printf("%s after %ld evaluations:\n", r.found ? "best" : "no safe point; the start",
              r.evaluations);
  for (std::size_t i = 0; i < o.params.size(); ++i)
    std::printf("  %s: %.6g (was %.6g)\n", o.params[i].key.c_str(), r.best[i], r.start[i]);
  row("start, train", r.train_start);
  row("best, train", r.train_best);
  row("start, check", r.check_start);
  row("best, check", r.check_best);
  std::printf("wrote %s/tune.json and %s/tune.jsonl\n", out_.c_str(), out_.c_str());
  return 0;
}

int CampaignCommand::run() const {
  if (!cmd_->parsed()) return -1;
  const int modes =
      (!file_.empty() ? 1 : 0) + (!report_.empty() ? 1 : 0) + (!collect_.empty() ? 1 : 0);
  if (modes != 1)
    throw Error("campaign", "a campaign file (with --out), or --report DIR, or --collect DIR");
  if (!set_.empty() && file_.empty())
    throw Error("--set", "with a campaign file: --report and --collect read what the run made");
  if (!report_.empty()) {
    sim::write_campaign_report(report_);
    std::printf("wrote %s/campaign.json and %s/report.html\n", report_.c_str(), report_.c_str());
    return 0;
  }
  if (!collect_.empty()) {
    const long n = sim::collect_campaign(collect_);
    sim::write_campaign_report(collect_);
    std::printf("merged %ld runs into %s/episodes.jsonl; wrote campaign.json and report.html\n", n,
                collect_.c_str());
    return 0;
  }
  if (out_.empty()) throw Error("--out", "a directory for the campaign's results");
  if (!tune_.empty() && !search_.empty()) throw Error("--tune", "not with --search");
  if (!tune_.empty()) return tune();
  if (!objective_.empty()) throw Error("--objective", "only with --tune");
  if (!search_.empty()) return search();
  if (slurm_) return slurm();
  const sim::Campaign campaign = load();
  sim::CampaignOptions options;
  options.out_dir = out_;
  options.jobs = jobs_;
  parse_shard(shard_, options.shard_index, options.shard_count);
  options.progress = progress_printer(quiet_);
  std::fprintf(stderr, "campaign %s: %ld episodes x %zu controllers on %s -> %s\n",
               campaign.name.c_str(), campaign.episodes, campaign.controllers.size(),
               campaign.scenario_file.c_str(), sim::campaign_results_file(options).c_str());
  const long made = sim::run_campaign(campaign, options);
  std::printf("%ld runs made now; results in %s\n", made,
              sim::campaign_results_file(options).c_str());
  if (options.shard_count == 1) {
    sim::write_campaign_report(out_);
    std::printf("wrote %s/campaign.json and %s/report.html\n", out_.c_str(), out_.c_str());
  }
  return 0;
}

}  // namespace dangerfield::app
