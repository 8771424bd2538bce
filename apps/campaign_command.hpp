// `dangerfield campaign`: run a campaign's episodes in worker processes,
// resume it, collect its Slurm parts, rebuild its report (docs/campaigns.md).
#pragma once

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "dangerfield/sim/campaign.hpp"

namespace dangerfield::app {

/// Adds the subcommand to `app`; run() runs it if it was parsed and returns
/// its exit code, or -1 if it was not. Bad options throw dangerfield::Error.
class CampaignCommand {
 public:
  explicit CampaignCommand(CLI::App& app);
  int run() const;

 private:
  CLI::App* cmd_ = nullptr;
  int search() const;
  int tune() const;
  sim::Campaign load() const;  // the campaign file with --set applied
  std::vector<std::string> tune_;
  std::vector<std::string> set_;  // --set KEY=VALUE
  std::string objective_;
  long tune_episodes_ = 40, check_episodes_ = 200;
  unsigned long train_seed_ = 0, check_seed_ = 0;
  int slurm() const;
  bool slurm_ = false, wait_ = false;
  int array_size_ = 0, cpus_per_task_ = 1;
  std::string partition_, time_;
  std::string file_, out_, report_, collect_, shard_, search_, controller_, algorithm_ = "crs2";
  int jobs_ = 0;
  long budget_ = 200;
  unsigned long search_seed_ = 1;
  bool quiet_ = false;
};

}  // namespace dangerfield::app
