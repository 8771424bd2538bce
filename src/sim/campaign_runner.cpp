// The campaign's runs in worker processes: the parent hands out (episode,
// controller) runs over pipes, appends each finished run's line to the
// results file, and resumes from it (docs/campaigns.md).
#include <fcntl.h>
#include <poll.h>
#include <sys/file.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <thread>

#include "dangerfield/io/text_file.hpp"
#include "dangerfield/sim/campaign.hpp"
#include "io/yaml_map.hpp"
#include "sim/campaign_detail.hpp"

namespace dangerfield::sim {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// The bad outcomes the progress counts, as in EpisodeOutcome::bad.
constexpr std::array<const char*, 4> kCounted = {"contact", "ssm", "stop", "not_done"};

void count_bad(const nlohmann::ordered_json& line, const Campaign& c, CampaignProgress& p) {
  const auto it = std::find(c.controllers.begin(), c.controllers.end(),
                            line.value("controller", std::string()));
  if (it == c.controllers.end() || !line.contains("bad")) return;
  auto& counts = p.bad[static_cast<std::size_t>(it - c.controllers.begin())];
  for (const auto& b : line["bad"])
    for (std::size_t i = 0; i < kCounted.size(); ++i)
      if (b == kCounted[i]) ++counts[i];
}

// DIR keeps copies of the campaign and base scenario files: a resume with
// other files would mix two campaigns in one results file.
void check_or_keep(const std::string& path, const std::string& text, const std::string& what) {
  if (fs::exists(path)) {
    if (io::read_text_file(path, io::kMaxYamlBytes) != text)
      throw Error(path, 0, "",
                  "holds another " + what +
                      " than this campaign's: its results are another campaign's; use another "
                      "--out, or restore the file this directory was run with");
    return;
  }
  write_file_atomically(path, text);
}

// The runs already in the results file; a last line cut off (the run was
// stopped while writing it) is removed, so that the run is made again.
std::set<std::pair<long, std::string>> read_done(const std::string& path, const Campaign& c,
                                                 CampaignProgress& p) {
  std::set<std::pair<long, std::string>> done;
  if (!fs::exists(path)) return done;
  {
    const std::string text = io::read_text_file(path, std::size_t{1} << 36);
    if (!text.empty() && text.back() != '\n')
      fs::resize_file(path, text.rfind('\n') == std::string::npos ? 0 : text.rfind('\n') + 1);
  }
  int line = 0;
  for (const nlohmann::ordered_json& j : read_json_lines(path)) {
    ++line;
    if (!j.contains("episode") || !j["episode"].is_number_integer() || !j.contains("controller") ||
        !j["controller"].is_string())
      throw Error(path, line, "", "a result line without episode and controller");
    done.insert({j["episode"].get<long>(), j["controller"].get<std::string>()});
    count_bad(j, c, p);
  }
  return done;
}

struct Worker {
  pid_t pid = -1;
  int to = -1, from = -1;
  bool busy = false;
  long episode = 0;
  int controller = 0;
  std::string buffer;
};

// A worker: reads "EPISODE CONTROLLER" lines, answers "WALL_S\tLINE" lines.
[[noreturn]] void worker_main(int in, int out, const Campaign& c, const CampaignBaseline& b,
                              const std::string& cases) {
  std::string buffer;
  char chunk[256];
  for (;;) {
    std::size_t nl;
    while ((nl = buffer.find('\n')) == std::string::npos) {
      const ssize_t n = ::read(in, chunk, sizeof chunk);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) ::_exit(0);
      buffer.append(chunk, static_cast<std::size_t>(n));
    }
    const std::string task = buffer.substr(0, nl);
    buffer.erase(0, nl + 1);
    long k = 0;
    int ctrl = 0;
    if (std::sscanf(task.c_str(), "%ld %d", &k, &ctrl) != 2) ::_exit(3);
    std::string reply;
    try {
      const EpisodeOutcome o = run_episode(c, b, draw_episode(c, k), ctrl, cases);
      reply = shortest(o.wall_s) + "\t" + shortest(o.summary.duration_s) + "\t" + o.line + "\n";
    } catch (const std::exception& e) {
      nlohmann::ordered_json j;
      j["episode"] = k;
      j["controller"] = c.controllers[static_cast<std::size_t>(ctrl)];
      j["error"] = e.what();
      reply = "0\t0\t" + j.dump() + "\n";
    }
    if (!write_all(out, reply)) ::_exit(4);
  }
}

// A worker process: it holds none of the parent's descriptors but its pipes
// (not the results' lock: a killed parent's lock is free at once), and the
// parent's death, even by SIGKILL, ends it.
Worker spawn(const Campaign& c, const CampaignBaseline& b, const std::string& cases,
             const std::vector<Worker>& others, int lock_fd) {
  int down[2], up[2];
  if (::pipe(down) != 0 || ::pipe(up) != 0)
    throw std::runtime_error(std::string("campaign: pipe: ") + std::strerror(errno));
  const pid_t pid = fork_worker("campaign");
  if (pid == 0) {
    ::close(lock_fd);
    ::close(down[1]);
    ::close(up[0]);
    for (const Worker& w : others) {
      ::close(w.to);
      ::close(w.from);
    }
    worker_main(down[0], up[1], c, b, cases);
  }
  ::close(down[0]);
  ::close(up[1]);
  Worker w;
  w.pid = pid;
  w.to = down[1];
  w.from = up[0];
  return w;
}

}  // namespace

bool write_all(int fd, const void* data, std::size_t n) {
  const auto* p = static_cast<const char*>(data);
  std::size_t off = 0;
  while (off < n) {
    const ssize_t w = ::write(fd, p + off, n - off);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return false;
    off += static_cast<std::size_t>(w);
  }
  return true;
}

pid_t fork_worker(const char* what) {
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error(std::string(what) + ": fork: " + std::strerror(errno));
  // The parent may have died before the request: then end now.
  if (pid == 0 && (::prctl(PR_SET_PDEATHSIG, SIGKILL) != 0 || ::getppid() != parent)) ::_exit(5);
  return pid;
}

std::vector<nlohmann::ordered_json> read_json_lines(const std::string& path) {
  const std::string text = io::read_text_file(path, std::size_t{1} << 36);
  std::vector<nlohmann::ordered_json> lines;
  std::size_t pos = 0;
  for (int line = 1;; ++line) {
    const std::size_t end = text.find('\n', pos);
    if (end == std::string::npos) break;  // the end, or a line cut off
    const std::string s = text.substr(pos, end - pos);
    pos = end + 1;
    try {
      lines.push_back(nlohmann::ordered_json::parse(s));
    } catch (const std::exception&) {
      throw Error(path, line, "", "not a line of JSON: " + io::excerpt(s));
    }
    if (!lines.back().is_object())
      throw Error(path, line, "", "not a JSON object: " + io::excerpt(s));
  }
  return lines;
}

std::string campaign_results_file(const CampaignOptions& o) {
  if (o.shard_count <= 1) return (fs::path(o.out_dir) / "episodes.jsonl").string();
  return (fs::path(o.out_dir) / "parts" /
          ("episodes-" + std::to_string(o.shard_index) + "-of-" + std::to_string(o.shard_count) +
           ".jsonl"))
      .string();
}

void prepare_campaign_dir(const Campaign& c, const std::string& out_dir) {
  if (out_dir.empty()) throw Error("--out", "a directory for the campaign's results");
  const fs::path dir(out_dir);
  fs::create_directories(dir / "cases");
  fs::create_directories(dir / "parts");
  check_or_keep((dir / "campaign.yaml").string(), io::read_text_file(c.file, io::kMaxYamlBytes),
                "campaign file");
  check_or_keep((dir / "scenario.yaml").string(), c.scenario_text, "base scenario");
  write_campaign_spec(c, out_dir);
}

void write_campaign_spec(const Campaign& c, const std::string& out_dir) {
  nlohmann::ordered_json j;
  j["name"] = c.name;
  j["file"] = fs::absolute(c.file).lexically_normal().string();
  j["scenario"] = fs::absolute(c.scenario_file).lexically_normal().string();
  j["controllers"] = c.controllers;
  j["episodes"] = c.episodes;
  write_file_atomically((fs::path(out_dir) / "spec.json").string(), j.dump(2) + "\n");
}

CampaignSpec read_campaign_spec(const std::string& out_dir) {
  const std::string path = (fs::path(out_dir) / "spec.json").string();
  if (!fs::exists(path))
    throw Error(path, 0, "", "missing: not the results directory of a campaign");
  CampaignSpec s;
  try {
    const auto j = nlohmann::json::parse(io::read_text_file(path, std::size_t{1} << 20));
    s.name = j.at("name").get<std::string>();
    s.file = j.at("file").get<std::string>();
    s.scenario_file = j.at("scenario").get<std::string>();
    s.controllers = j.at("controllers").get<std::vector<std::string>>();
    s.episodes = j.at("episodes").get<long>();
  } catch (const nlohmann::json::exception& e) {
    throw Error(path, 0, "", std::string("not a campaign's spec.json: ") + e.what());
  }
  return s;
}

std::string slurm_script(const Campaign& c, const SlurmOptions& o) {
  if (o.array_size < 1 || o.array_size > 100000) throw Error("--array-size", "1 to 100000 tasks");
  if (o.cpus_per_task < 1 || o.cpus_per_task > 1024) throw Error("--cpus-per-task", "1 to 1024");
  // Quoted for the shell: single quotes, each one inside closed and escaped.
  const auto q = [](const std::string& s) {
    std::string out = "'";
    for (char ch : s) out += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
    return out + "'";
  };
  const auto safe = [](const std::string& s, const char* what) {
    for (char ch : s)
      if (ch == '\n' || ch == '\r') throw Error(what, "a value on one line");
    return s;
  };
  const std::string out = fs::absolute(o.out_dir).lexically_normal().string();
  std::string t = "#!/bin/bash\n# The campaign " + c.name + " (" + c.file +
                  ") as a Slurm job array, written by dangerfield campaign --slurm.\n"
                  "# Each array task runs its shard of the episodes into parts/; then:\n"
                  "#   dangerfield campaign --collect " +
                  out + "\n";
  t += "#SBATCH --job-name=" + safe("dangerfield-" + c.name, "name") + "\n";
  t += "#SBATCH --array=0-" + std::to_string(o.array_size - 1) + "\n";
  t += "#SBATCH --cpus-per-task=" + std::to_string(o.cpus_per_task) + "\n";
  t += "#SBATCH --ntasks=1\n";
  t += "#SBATCH --output=" + safe(out, "--out") + "/slurm/task-%a.log\n";
  if (!o.partition.empty()) t += "#SBATCH --partition=" + safe(o.partition, "--partition") + "\n";
  if (!o.time_limit.empty()) t += "#SBATCH --time=" + safe(o.time_limit, "--time") + "\n";
  t += "set -euo pipefail\n";
  if (!o.data_dir.empty()) t += "export DANGERFIELD_DATA_DIR=" + q(o.data_dir) + "\n";
  t += "exec " + q(o.program) + " campaign " + q(fs::absolute(c.file).lexically_normal().string()) +
       " --out " + q(out) + " --shard \"${SLURM_ARRAY_TASK_ID}/" + std::to_string(o.array_size) +
       "\" --jobs \"${SLURM_CPUS_PER_TASK:-1}\" --quiet";
  for (const std::string& setting : c.settings) t += " --set " + q(setting);
  t += "\n";
  return t;
}

namespace {

// Held for the life of a run: one run at a time appends to a results file
// (the kernel frees it when the process ends, however it ends).
class ResultsLock {
 public:
  explicit ResultsLock(const std::string& results)
      : path_(results + ".lock"), fd_(::open(path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644)) {
    if (fd_ < 0 || ::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      if (fd_ >= 0) ::close(fd_);
      throw Error(results, 0, "",
                  "another run of this campaign is appending to it (" + path_ +
                      " is locked); wait for it, or stop it first");
    }
  }
  ~ResultsLock() { ::close(fd_); }
  ResultsLock(const ResultsLock&) = delete;
  ResultsLock& operator=(const ResultsLock&) = delete;
  int fd() const noexcept { return fd_; }

 private:
  std::string path_;
  int fd_;
};

using Run = std::pair<long, int>;  // (episode, controller index)

// The shard's runs not yet in the results file; p counts all and the resumed.
std::vector<Run> runs_to_make(const Campaign& c, const CampaignOptions& o,
                              const std::string& results, CampaignProgress& p) {
  p.controllers = c.controllers;
  p.bad.assign(c.controllers.size(), {0, 0, 0, 0});
  const auto done = read_done(results, c, p);
  std::vector<Run> runs;
  for (long k = o.shard_index; k < c.episodes; k += o.shard_count)
    for (int i = 0; i < static_cast<int>(c.controllers.size()); ++i) {
      ++p.total;
      if (done.count({k, c.controllers[static_cast<std::size_t>(i)]}) != 0) {
        ++p.done;
        ++p.resumed;
      } else {
        runs.push_back({k, i});
      }
    }
  return runs;
}

void write_baseline(const fs::path& dir, const Campaign& c, const CampaignBaseline& baseline) {
  nlohmann::ordered_json b;
  b["nominal_cycle_s"] = baseline.nominal_cycle_s;
  b["controllers"] = c.controllers;
  b["cycle_time_s"] = baseline.cycle_time_s;
  write_file_atomically((dir / "baseline.json").string(), b.dump(2) + "\n");
}

// The results file, appended to line by line: each line flushed, synced to
// disk every 10 s and at the end, so that a resume goes on from the last.
class ResultsFile {
 public:
  explicit ResultsFile(const std::string& path) : path_(path), f_(std::fopen(path.c_str(), "a")) {
    if (f_ == nullptr) throw std::runtime_error(path + ": cannot append");
  }
  ~ResultsFile() {
    if (f_ != nullptr) std::fclose(f_);
  }
  ResultsFile(const ResultsFile&) = delete;
  ResultsFile& operator=(const ResultsFile&) = delete;
  void append(const std::string& line) {
    std::fwrite(line.data(), 1, line.size(), f_);
    std::fputc('\n', f_);
    std::fflush(f_);
    if (Clock::now() - last_sync_ > std::chrono::seconds(10)) {
      ::fsync(::fileno(f_));
      last_sync_ = Clock::now();
    }
  }
  void close() {
    ::fsync(::fileno(f_));
    std::FILE* f = f_;
    f_ = nullptr;
    if (std::fclose(f) != 0) throw std::runtime_error(path_ + ": write failed");
  }

 private:
  std::string path_;
  std::FILE* f_;
  Clock::time_point last_sync_ = Clock::now();
};

// The worker processes, each fed one run at a time. A worker that dies (it
// should not) has its run recorded as an error and another takes its place.
// On an exception (a progress callback's: a binding's caller interrupted
// it) the destructor stops and reaps them.
class WorkerPool {
 public:
  // (the run's line, its wall time (s), its simulated time (s))
  using Record = std::function<void(const std::string&, double, double)>;

  WorkerPool(const Campaign& c, const CampaignBaseline& baseline, std::string cases, int lock_fd,
             int jobs)
      : c_(c), baseline_(baseline), cases_(std::move(cases)), lock_fd_(lock_fd) {
    std::signal(SIGPIPE, SIG_IGN);  // a dead worker's pipe: its run is an error, not ours
    for (int i = 0; i < jobs; ++i)
      workers_.push_back(spawn(c_, baseline_, cases_, workers_, lock_fd_));
  }
  ~WorkerPool() {
    for (Worker& w : workers_) {
      ::kill(w.pid, SIGTERM);
      ::close(w.to);
      ::close(w.from);
      int status = 0;
      ::waitpid(w.pid, &status, 0);
    }
  }
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  // Every run, recorded as its worker answers.
  void run(const std::vector<Run>& runs, const Record& record) {
    runs_ = &runs;
    next_ = 0;
    for (Worker& w : workers_) feed(w);
    while (std::any_of(workers_.begin(), workers_.end(), [](const Worker& w) { return w.busy; })) {
      std::vector<pollfd> fds;
      std::vector<Worker*> who;
      for (Worker& w : workers_)
        if (w.busy) {
          fds.push_back({w.from, POLLIN, 0});
          who.push_back(&w);
        }
      if (::poll(fds.data(), fds.size(), -1) < 0) {
        if (errno == EINTR) continue;
        throw std::runtime_error(std::string("campaign: poll: ") + std::strerror(errno));
      }
      for (std::size_t i = 0; i < fds.size(); ++i)
        if ((fds[i].revents & (POLLIN | POLLHUP | POLLERR)) != 0) read_from(*who[i], record);
    }
  }

  // The end: every worker told (its input closed) and reaped.
  void close() {
    for (Worker& w : workers_) {
      ::close(w.to);
      int status = 0;
      ::waitpid(w.pid, &status, 0);
      ::close(w.from);
    }
    workers_.clear();
  }

 private:
  void feed(Worker& w) {
    if (next_ >= runs_->size()) return;
    w.episode = (*runs_)[next_].first;
    w.controller = (*runs_)[next_].second;
    ++next_;
    w.busy = write_all(w.to, std::to_string(w.episode) + " " + std::to_string(w.controller) + "\n");
  }

  // A reply ("WALL_S\tSIM_S\tLINE") when complete, or the worker's death.
  void read_from(Worker& w, const Record& record) {
    char chunk[65536];
    const ssize_t n = ::read(w.from, chunk, sizeof chunk);
    if (n > 0) {
      w.buffer.append(chunk, static_cast<std::size_t>(n));
      const std::size_t nl = w.buffer.find('\n');
      if (nl == std::string::npos) return;
      const std::string reply = w.buffer.substr(0, nl);
      w.buffer.erase(0, nl + 1);
      const std::size_t t1 = reply.find('\t'), t2 = reply.find('\t', t1 + 1);
      record(reply.substr(t2 + 1), std::strtod(reply.c_str(), nullptr),
             std::strtod(reply.c_str() + t1 + 1, nullptr));
      w.busy = false;
      feed(w);
      return;
    }
    if (n < 0 && errno == EINTR) return;
    // The worker died in the middle of a run: the run is recorded as such, a new worker takes
    // over.
    int status = 0;
    ::waitpid(w.pid, &status, 0);
    ::close(w.to);
    ::close(w.from);
    nlohmann::ordered_json j;
    j["episode"] = w.episode;
    j["controller"] = c_.controllers[static_cast<std::size_t>(w.controller)];
    j["error"] =
        WIFSIGNALED(status)
            ? "the worker process died of signal " + std::to_string(WTERMSIG(status))
            : "the worker process exited with status " + std::to_string(WEXITSTATUS(status));
    record(j.dump(), 0.0, 0.0);
    std::vector<Worker> others;
    for (const Worker& x : workers_)
      if (&x != &w) others.push_back(x);
    w = spawn(c_, baseline_, cases_, others, lock_fd_);
    feed(w);
  }

  const Campaign& c_;
  const CampaignBaseline& baseline_;
  std::string cases_;
  int lock_fd_;
  std::vector<Worker> workers_;
  const std::vector<Run>* runs_ = nullptr;
  std::size_t next_ = 0;
};

}  // namespace

long run_campaign(const Campaign& c, const CampaignOptions& o) {
  if (o.shard_count < 1 || o.shard_index < 0 || o.shard_index >= o.shard_count)
    throw Error("--shard", "I/K with 0 <= I < K");
  if (o.jobs < 0 || o.jobs > 1024) throw Error("--jobs", "0 (every core) to 1024 worker processes");
  prepare_campaign_dir(c, o.out_dir);
  const fs::path dir(o.out_dir);
  const std::string results = campaign_results_file(o);
  const ResultsLock lock(results);
  CampaignProgress p;
  const std::vector<Run> runs = runs_to_make(c, o, results, p);
  if (runs.empty()) {
    if (o.progress) o.progress(p);
    return 0;
  }
  // The reference runs with nobody, before the workers (they inherit it).
  const CampaignBaseline baseline = run_baseline(c);
  write_baseline(dir, c, baseline);
  ResultsFile out(results);
  int jobs =
      o.jobs > 0 ? o.jobs : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  jobs = static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(jobs), runs.size()));
  p.jobs = jobs;
  WorkerPool pool(c, baseline, (dir / "cases").string(), lock.fd(), jobs);
  const auto start = Clock::now();
  long made = 0;
  pool.run(runs, [&](const std::string& line, double wall, double sim) {
    out.append(line);
    ++made;
    ++p.done;
    p.busy_s += wall;
    p.sim_s += sim;
    p.elapsed_s = std::chrono::duration<double>(Clock::now() - start).count();
    try {
      count_bad(nlohmann::ordered_json::parse(line), c, p);
    } catch (const std::exception&) {
    }
    if (o.progress) o.progress(p);
  });
  pool.close();
  out.close();
  return made;
}

long collect_campaign(const std::string& out_dir) {
  const fs::path dir(out_dir), parts = dir / "parts";
  if (!fs::is_directory(parts)) throw Error(parts.string(), 0, "", "no parts directory to collect");
  // (episode, controller index) -> line; the controllers' order is the campaign's.
  const CampaignSpec c = read_campaign_spec(out_dir);
  std::map<std::pair<long, int>, std::string> runs;
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(parts))
    if (e.path().extension() == ".jsonl") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  for (const fs::path& f : files) {
    int line = 0;
    for (const nlohmann::ordered_json& j : read_json_lines(f.string())) {
      ++line;
      const auto it = std::find(c.controllers.begin(), c.controllers.end(),
                                j.value("controller", std::string()));
      if (it == c.controllers.end() || !j.contains("episode"))
        throw Error(f.string(), line, "", "a result line of another campaign");
      runs[{j["episode"].get<long>(), static_cast<int>(it - c.controllers.begin())}] = j.dump();
    }
  }
  std::string merged;
  for (const auto& [key, s] : runs) merged += s + "\n";
  write_file_atomically((dir / "episodes.jsonl").string(), merged);
  return static_cast<long>(runs.size());
}

}  // namespace dangerfield::sim
