// Campaigns (`dangerfield campaign`): thousands of simulated episodes of one
// cell over sampled people and trackers, every controller on the same
// people, run in worker processes with resumable results, a report, and a
// search for the worst behaviour. docs/campaigns.md.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "dangerfield/sim/simulator.hpp"

namespace dangerfield::sim {

/// How one parameter is drawn (campaign files: {uniform: [a, b]},
/// {normal: [mean, sd], min: lo, max: hi}, {choice: [...], weights: [...]},
/// {fixed: v} or a bare value). A named parameter's values are indices into
/// its vocabulary (CampaignParam::names).
struct Distribution {
  enum class Kind { kFixed, kUniform, kNormal, kChoice };
  Kind kind = Kind::kFixed;
  double a = 0.0, b = 0.0;  ///< fixed: a; uniform: [a, b]; normal: mean a, sd b.
  double lo = -std::numeric_limits<double>::infinity();  ///< normal: drawn within [lo, hi].
  double hi = std::numeric_limits<double>::infinity();
  std::vector<double> values;   ///< choice: the values.
  std::vector<double> weights;  ///< choice: their weights (empty: equal).
  /// The box the values lie in (the search's bounds): [lower, upper].
  std::pair<double, double> box() const;
  double lower() const { return box().first; }
  double upper() const { return box().second; }
};

/// The parameters of an episode: the number of people, the tracker's, then
/// kPersonParams for each of max_people, then (Campaign::work) kWorkParams
/// for each of them: the order of its draw vector.
enum CampaignParam : int {
  kPeopleCount,
  kRateHz,
  kLatencyS,
  kNoiseM,
  kDropout,
  kLowConfidence,
  kLossPerMin,
  kLossS,
  kLayout,         ///< nite15, azure_kinect32: the joints the camera reports.
  kEntry,          ///< south, east, north, west: the side of the cell they come from.
  kEntryOffsetM,   ///< Along that side, from the line through the base (m).
  kHeadingDeg,     ///< Facing while they stay, from facing the goal (deg).
  kSpeedMps,       ///< Walking speed (m/s).
  kGoal,           ///< A place of the campaign, across (the cell), random (a point).
  kGoalAngleDeg,   ///< The random point's bearing from the base (deg).
  kGoalRadiusM,    ///< And its distance (m).
  kStopDistanceM,  ///< How far before the goal point they stop (m).
  kReach,          ///< none, left, right: which hand reaches to the goal.
  kReachHeightM,   ///< Where (height of the hand, m).
  kStayS,          ///< How long they stay at the goal (s).
  kVisits,         ///< How many times they come.
  kArrivalPhase,   ///< When they first reach the goal, in task cycles from t = 0.
  kHeightM,        ///< Standing height (m).
  // Work while they stay (a campaign that gives any of these keys; docs/campaigns.md, "Work"):
  kReachPerMin,   ///< Reaches a minute while they stay, hand after hand (0: the one reach).
  kReachSpreadM,  ///< Their own work: a reach lands within this of the goal point (m).
  kSharedShare,   ///< The share of the reaches that go into the shared area instead.
  kSharedDepthM,  ///< How far past the goal point toward the base those go (m).
  kReachHoldS,    ///< How long a hand stays where it reached, on average (s).
  kParamCount
};
constexpr int kEpisodeParams = kEntry;                   ///< The per-episode ones.
constexpr int kPersonParams = kReachPerMin - kEntry;     ///< The per-person ones (a visit).
constexpr int kWorkParams = kParamCount - kReachPerMin;  ///< The per-person work ones.
constexpr int kMaxCampaignPeople = 6;

/// A parameter's key in the campaign file ("people.speed_mps"), its sane
/// range and unit, its vocabulary if named, whether it is an integer.
struct CampaignParamInfo {
  const char* section;  ///< "people" or "tracker".
  const char* key;
  double lo, hi;
  const char* unit;
  bool integer;
};
const CampaignParamInfo& param_info(int param);

struct Campaign {
  std::string file;  ///< The campaign file (messages, the report).
  std::string name;
  std::string scenario_file;             ///< The base scenario (cell, robot, task, controller).
  std::string scenario_text;             ///< Its text, read once (and --set's keys set).
  std::vector<std::string> settings;     ///< The --set KEY=VALUE applied (apply_settings).
  Scenario base;                         ///< Parsed (its people are replaced).
  std::vector<std::string> controllers;  ///< Names (docs/ssm.md); each episode runs them all.
  long episodes = 0;
  std::uint64_t seed = 1;
  double duration_s = 0.0;        ///< The longest an episode runs; it ends when the task is done.
  double entry_distance_m = 3.5;  ///< People start this far from the base.
  int max_people = 1;             ///< The largest people.count.
  /// The named points people go to (x, y on the floor, base frame).
  std::vector<std::pair<std::string, std::array<double, 2>>> places;
  std::vector<std::string> goals;  ///< The goal vocabulary: the places, across, random.
  std::array<Distribution, kParamCount> dist;
  /// The file gives a work key (people.reach_per_min ...): the draw vector
  /// holds kWorkParams more per person, after every person's visit ones (so
  /// that a campaign without them draws as it did before they existed).
  bool work = false;
  /// The dimension of an episode's draw vector.
  int dimension() const {
    return kEpisodeParams + (kPersonParams + (work ? kWorkParams : 0)) * max_people;
  }
  /// The parameter of a slot of the draw vector, and the slot of a person's parameter.
  int param_of_slot(int slot) const;
  int slot_of(int person, int param) const;
};

/// Sets keys of the campaign's base scenario (`dangerfield campaign --set
/// KEY=VALUE`, in order): its text (so a results directory made with other
/// settings refuses to resume) and `base`, checked as the scenario file
/// would be; Error("--set") names what was wrong. The people, the task, the
/// controller and the name stay the campaign's.
void apply_settings(Campaign& campaign, const std::vector<std::string>& settings);

/// Loads and validates a campaign file; io::ConfigError names the file, line
/// and key of anything wrong (docs/campaigns.md).
Campaign load_campaign(const std::string& path);
Campaign parse_campaign(const std::string& text, const std::string& path);

/// Episode k's draw: its seed and parameters, a function of (campaign seed, k)
/// only (every controller and every shard sees the same).
struct EpisodeDraw {
  long episode = 0;
  std::uint32_t seed = 0;  ///< The scenario's seed (the trackers' noise).
  std::vector<double> x;   ///< Campaign::dimension() values, in CampaignParam order.
};
EpisodeDraw draw_episode(const Campaign& campaign, long k);
/// The values of x rounded and clamped as the draws are (integers, the
/// box): the search's points become episodes this way.
std::vector<double> snap_draw(const Campaign& campaign, std::vector<double> x);

/// What the episodes share, from the base scenario with nobody: each
/// controller's mean cycle time (the cycle-time loss's reference) and the
/// nominal cycle (arrival phases count in it: the base controller's).
struct CampaignBaseline {
  std::vector<double> cycle_time_s;  ///< Per controller, as Campaign::controllers.
  double nominal_cycle_s = 0.0;
};
CampaignBaseline run_baseline(const Campaign& campaign);

/// The episode's scenario under a controller, built as a value (what
/// run_episode runs): the base scenario with the episode's name, length,
/// seed and people (with_people), ending when the task is done. `file`
/// names it in messages. Throws Error for a controller that cannot run the
/// base's task. Setup only.
Scenario episode_scenario(const Campaign& campaign, const CampaignBaseline& baseline,
                          const EpisodeDraw& draw, const std::string& controller,
                          const std::string& file);
/// The same episode as an ordinary scenario file for `dangerfield sim`,
/// placed in `dir` (the base's relative files are rewritten relative to
/// it): read back, it is episode_scenario's scenario, every number exact.
std::string episode_scenario_yaml(const Campaign& campaign, const CampaignBaseline& baseline,
                                  const EpisodeDraw& draw, const std::string& controller,
                                  const std::string& dir);

/// One episode run by one controller: the line of episodes.jsonl and what
/// makes it bad.
struct EpisodeOutcome {
  std::string line;              ///< JSON, without the newline (deterministic: no wall time).
  std::vector<std::string> bad;  ///< contact, ssm, stop, not_done, static_contact, limits.
  SimSummary summary;
  double wall_s = 0.0;  ///< The run's wall time (not in the line).
};
/// Runs it (without outputs; it ends when the task is done) and, if it is
/// bad and `cases_dir` is not empty, writes its scenario to
/// cases_dir/epNNNNNN-CONTROLLER.yaml (or case_name).
EpisodeOutcome run_episode(const Campaign& campaign, const CampaignBaseline& baseline,
                           const EpisodeDraw& draw, int controller, const std::string& cases_dir,
                           const std::string& case_name = "");
/// The case file's name of episode k under a controller.
std::string case_file_name(long episode, const std::string& controller);

/// How run_campaign runs.
struct CampaignOptions {
  std::string out_dir;
  int jobs = 0;  ///< Worker processes; 0: every core.
  /// Run only the episodes k with k % shard_count == shard_index, into
  /// out_dir/parts/episodes-I-of-K.jsonl (Slurm array tasks).
  int shard_index = 0, shard_count = 1;
  /// Called after every finished run with the running counts.
  std::function<void(const struct CampaignProgress&)> progress;
};
struct CampaignProgress {
  long done = 0, total = 0;  ///< Runs (episode x controller), this shard's.
  long resumed = 0;          ///< Of `done`, found in the file at the start.
  double elapsed_s = 0.0;
  double sim_s = 0.0, busy_s = 0.0;  ///< Simulated and worker wall time of this session's runs.
  int jobs = 0;
  std::vector<std::string> controllers;
  std::vector<std::array<long, 4>> bad;  ///< Per controller: contact, ssm, stop, not_done.
};
/// The results file of a run (episodes.jsonl, or the shard's part).
std::string campaign_results_file(const CampaignOptions& options);
/// Runs the campaign's remaining episodes (those not in the results file
/// yet) in worker processes, appending a line per run. Refuses an out_dir
/// that holds another campaign (its copy of the campaign or scenario file
/// differs). Returns the number of runs made now.
long run_campaign(const Campaign& campaign, const CampaignOptions& options);

/// The worst case, searched: a derivative-free global optimiser (NLopt's
/// CRS2 or ISRES) over the box of the campaign's distributions (the values
/// snapped as draws are), each evaluation one episode of one controller.
enum class SearchObjective {
  kWorstSeparation,    ///< Minimise the episode's least separation S.
  kWorstSsmViolation,  ///< Maximise its time with S < S_p while moving.
};
struct SearchOptions {
  SearchObjective objective = SearchObjective::kWorstSeparation;
  int controller = 0;              ///< Index into Campaign::controllers.
  long budget = 100;               ///< Episodes.
  std::string algorithm = "crs2";  ///< crs2 or isres.
  std::uint64_t seed = 1;          ///< The optimiser's and the episodes' trackers'.
  /// Each evaluation's line goes to out_dir/search-OBJECTIVE-CONTROLLER.jsonl
  /// and the best one's scenario to out_dir/cases/; empty: nothing written.
  std::string out_dir;
  std::function<void(long evaluations, double best)> progress;
};
struct SearchResult {
  std::vector<double> best_x;
  double best = 0.0;  ///< The objective: S (m), or -(violation time) (s).
  long evaluations = 0;
  std::string best_line;  ///< Its line (as in episodes.jsonl, with "search" fields).
  std::string best_case;  ///< Its case file, relative to out_dir ("" if not written).
};
const char* to_string(SearchObjective objective);
bool search_objective_from_string(const std::string& name, SearchObjective& out);
/// The objective's value of an outcome line (smaller is worse for the people).
double search_value(SearchObjective objective, const SimSummary& summary);
SearchResult search_worst(const Campaign& campaign, const CampaignBaseline& baseline,
                          const SearchOptions& options);
/// The optimiser alone: minimises f over the box [lower, upper] with at most
/// `budget` evaluations (NLopt, `algorithm` crs2 or isres, seeded); returns
/// the best point and value. Throws Error for an unknown algorithm.
std::pair<std::vector<double>, double> minimise_in_box(
    const std::function<double(const std::vector<double>&)>& f, const std::vector<double>& lower,
    const std::vector<double>& upper, long budget, const std::string& algorithm,
    std::uint64_t seed);

/// Gains tuned by the campaign (`dangerfield campaign --tune KEY=LO:HI ...
/// --objective throughput`, docs/campaigns.md "Tuning"): NLopt over the box
/// of the base scenario's numbers, each evaluation `episodes` paired episodes
/// of the tuned controller and `ssm` on the training seed's draws, the value
/// the mean paired throughput relative to `ssm` (as campaign.json's
/// paired_vs_ssm), subject to 0 contacts while moving and 0 s of S < S_p in
/// every episode; the best point and the start are then checked on another
/// seed's draws.
struct TuneParam {
  std::string key;  ///< As in the scenario file: "supervisor.df_sup", "generator.guard_beta".
  double lo = 0.0, hi = 0.0;
};
/// "KEY=LO:HI" (LO <= HI, both finite, KEY one of tune_keys()); Error("--tune") otherwise.
TuneParam parse_tune_param(const std::string& spec);
/// The keys --tune accepts.
std::vector<std::string> tune_keys();
/// The scenario's value of a key (Error for an unknown key).
double tuned_value(const Scenario& scenario, const std::string& key);
/// A scenario file's text with the key's value set (its comments are not kept).
std::string set_tuned_text(const std::string& text, const std::string& file, const std::string& key,
                           double value);

struct TuneOptions {
  std::vector<TuneParam> params;
  std::string controller = "danger_field+ssm";   ///< Tuned against `ssm`.
  long budget = 30;                              ///< Evaluations.
  long episodes = 40;                            ///< Paired episodes per evaluation, >= 2.
  long check_episodes = 200;                     ///< On the check seed, >= 2.
  std::uint64_t train_seed = 1, check_seed = 2;  ///< Campaign seeds of the draws; different.
  std::string algorithm = "crs2";
  std::uint64_t optimiser_seed = 1;
  int jobs = 0;  ///< Worker processes; 0: every core.
  /// out_dir/tune.jsonl (a line per evaluation) and out_dir/tune.json; empty: none.
  std::string out_dir;
  std::function<void(long evaluations, double best_relative)> progress;
};
/// Paired episodes of the tuned controller against `ssm`.
struct TunePaired {
  long episodes = 0;
  double relative = 0.0, ci_lo = 0.0, ci_hi = 0.0;  ///< Mean paired throughput relative to ssm.
  long contact_episodes = 0;                        ///< With a contact while moving.
  long violation_episodes = 0;                      ///< With S < S_p while moving.
  double violation_s = 0.0;
  bool feasible() const { return contact_episodes == 0 && violation_episodes == 0; }
};
struct TuneResult {
  std::vector<double> start, best;  ///< The base scenario's values, the best found.
  TunePaired train_start, train_best, check_start, check_best;
  long evaluations = 0;
  bool found = false;  ///< A feasible point was evaluated (else best = start).
  std::string json;    ///< tune.json's text.
};
TuneResult tune_campaign(const Campaign& campaign, const TuneOptions& options);

/// Creates out_dir (cases/, parts/) with its copies of the campaign and base
/// scenario files, or checks that it holds this campaign (Error otherwise).
void prepare_campaign_dir(const Campaign& campaign, const std::string& out_dir);

/// A Slurm job array for the campaign: each array task runs its shard
/// (--shard I/K) into out_dir/parts/, its log in out_dir/slurm/.
struct SlurmOptions {
  std::string out_dir;
  std::string program;     ///< The dangerfield binary the tasks run (absolute).
  std::string data_dir;    ///< DANGERFIELD_DATA_DIR for the tasks, or empty.
  int array_size = 16;     ///< K: array tasks (shards).
  int cpus_per_task = 1;   ///< Worker processes of each task.
  std::string partition;   ///< Or empty: the cluster's default.
  std::string time_limit;  ///< sbatch --time, or empty.
};
/// The sbatch script's text.
std::string slurm_script(const Campaign& campaign, const SlurmOptions& options);

/// Merges out_dir/parts/*.jsonl into out_dir/episodes.jsonl (sorted by
/// episode and controller, each run once). Returns the runs merged.
long collect_campaign(const std::string& out_dir);

/// Reads out_dir/episodes.jsonl and writes out_dir/campaign.json and the
/// self-contained out_dir/report.html. Returns campaign.json's text.
std::string write_campaign_report(const std::string& out_dir);

}  // namespace dangerfield::sim
