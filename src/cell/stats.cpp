// Cycle statistics, their report, and the real-time settings of the loop thread.
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>
#include <sstream>

#include "dangerfield/cell/cell.hpp"

namespace dangerfield::cell {

LatencyHistogram::LatencyHistogram(double max_us)
    : bins_(static_cast<std::size_t>(std::max(1.0, std::ceil(max_us))), 0) {}

void LatencyHistogram::add(double us) noexcept {
  if (!(us >= 0.0)) us = 0.0;  // NaN and clock steps count as 0
  ++count_;
  max_ = std::max(max_, us);
  const auto bin = static_cast<std::size_t>(us);
  if (bin < bins_.size())
    ++bins_[bin];
  else
    ++over_;
}

LatencyStats LatencyHistogram::stats() const {
  LatencyStats s;
  s.count = count_;
  s.max_us = max_;
  if (count_ == 0) return s;
  // The upper edge of the bin holding the q-quantile (beyond the bins: the max).
  const auto quantile = [&](double q) {
    const long rank = std::max(1L, static_cast<long>(std::ceil(q * static_cast<double>(count_))));
    long seen = 0;
    for (std::size_t b = 0; b < bins_.size(); ++b) {
      seen += bins_[b];
      if (seen >= rank) return std::min(static_cast<double>(b + 1), max_);
    }
    return max_;
  };
  s.p50_us = quantile(0.5);
  s.p99_us = quantile(0.99);
  s.p999_us = quantile(0.999);
  return s;
}

RealtimeReport apply_realtime(const RealtimeConfig& c) {
  RealtimeReport r;
  if (c.lock_memory) {
    if (::mlockall(MCL_CURRENT | MCL_FUTURE) == 0)
      r.locked = true;
    else
      r.warnings.push_back(std::string("mlockall refused (") + std::strerror(errno) +
                           "): memory may be paged out. Raise the memlock limit (ulimit -l "
                           "unlimited, or memlock in /etc/security/limits.conf) or run as root.");
  }
  if (c.cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(c.cpu, &set);
    const int err = ::pthread_setaffinity_np(::pthread_self(), sizeof set, &set);
    if (err == 0)
      r.pinned = true;
    else
      r.warnings.push_back("pinning to CPU " + std::to_string(c.cpu) + " refused (" +
                           std::strerror(err) + ")");
  }
  if (c.fifo_priority > 0) {
    sched_param p{};
    p.sched_priority = c.fifo_priority;
    const int err = ::pthread_setschedparam(::pthread_self(), SCHED_FIFO, &p);
    if (err == 0)
      r.fifo = true;
    else
      r.warnings.push_back("SCHED_FIFO priority " + std::to_string(c.fifo_priority) + " refused (" +
                           std::strerror(err) +
                           "): the loop runs with normal scheduling and may miss cycles under "
                           "load. Run as root, grant CAP_SYS_NICE (setcap cap_sys_nice+ep), or "
                           "set rtprio in /etc/security/limits.conf.");
  }
  return r;
}

namespace {

// Every counter of FaultCounters, from its one list (for_each_fault).
nlohmann::json faults_json(const FaultCounters& f) {
  nlohmann::json j = nlohmann::json::object();
  for_each_fault(f, [&](const char* name, long count) { j[name] = count; });
  return j;
}

nlohmann::json latency_json(const LatencyStats& s) {
  return {{"count", s.count},
          {"p50_us", s.p50_us},
          {"p99_us", s.p99_us},
          {"p999_us", s.p999_us},
          {"max_us", s.max_us}};
}

nlohmann::json datagram_json(const drivers::DatagramCounters& c) {
  return {{"datagrams", c.datagrams}, {"foreign", c.foreign}, {"oversized", c.oversized}};
}

}  // namespace

long LinkCounters::at(std::string_view key) const {
  for (const auto& [name, count] : counts)
    if (name == key) return count;
  throw std::out_of_range("the " + (protocol.empty() ? std::string("robot") : protocol) +
                          " link reports no counter '" + std::string(key) + "'");
}

std::string RunStats::to_json() const {
  // The link's counters as it reported them, and the joints the loop rejected.
  nlohmann::json link_json = nlohmann::json::object();
  for (const auto& [name, count] : link.counts) link_json[name] = count;
  link_json["rejected"] = robot_rejected;
  if (!link.last_message.empty()) link_json["last_message"] = link.last_message;
  nlohmann::json j = {{"duration_s", duration_s},
                      {"cycles", cycles},
                      {"hold_replies", hold_replies},
                      {"late", late},
                      {"missed_cycles", missed_cycles},
                      {"not_ready", not_ready},
                      {"log_dropped", log_dropped},
                      {"compute", latency_json(compute)},
                      {"jitter", latency_json(jitter)},
                      {"message_age", latency_json(message_age)},
                      {"faults", faults_json(faults)},
                      {"transitions", transitions},
                      {"final_state", to_string(final_state)},
                      {"cycles_completed", cycles_completed},
                      {"realtime",
                       {{"fifo", realtime.fifo},
                        {"locked", realtime.locked},
                        {"pinned", realtime.pinned},
                        {"warnings", realtime.warnings}}}};
  j[link.protocol.empty() ? "robot" : link.protocol] = link_json;
  if (force) {
    nlohmann::json f = datagram_json(*force);
    f.update({{"records", force->records},
              {"malformed", force->malformed},
              {"reordered", force->reordered},
              {"lost", force->lost},
              {"status_errors", force->status_errors},
              {"restarts", force->restarts},
              {"start_requests", force->start_requests},
              {"out_of_range", force_out_of_range},
              {"max_external_force_n", max_external_force_n}});
    j["netft"] = f;
  }
  if (tracker) {
    nlohmann::json t = datagram_json(*tracker);
    t.update({{"accepted", tracker->accepted},
              {"malformed", tracker->malformed},
              {"reordered", tracker->reordered},
              {"restarts", tracker->restarts},
              {"unknown_person", person_unknown},
              {"identity_jumps", identity_jumps},
              {"unknown_pushes", unknown_pushes}});
    j["tracker"] = t;
  }
  return j.dump(2);
}

std::string RunStats::to_text() const {
  std::ostringstream o;
  char line[256];
  const auto row = [&](const char* name, const LatencyStats& s) {
    std::snprintf(line, sizeof line, "  %-12s p50 %8.1f  p99 %8.1f  p99.9 %8.1f  max %9.1f us\n",
                  name, s.p50_us, s.p99_us, s.p999_us, s.max_us);
    o << line;
  };
  std::snprintf(line, sizeof line,
                "%.1f s, %ld cycles (+%ld holding), final state %s, %d task cycles done\n",
                duration_s, cycles, hold_replies, to_string(final_state), cycles_completed);
  o << line;
  row("compute", compute);
  row("jitter", jitter);
  row("message age", message_age);
  std::snprintf(line, sizeof line,
                "  missed cycles %ld (late %ld, rejected %ld, by the %s link %ld)\n", missed_cycles,
                late, robot_rejected, link.protocol.empty() ? "robot" : link.protocol.c_str(),
                link.missed);
  o << line;
  if (!link.protocol.empty()) {
    o << "  " << link.protocol << ':';
    for (std::size_t i = 0; i < link.counts.size(); ++i)
      o << (i == 0 ? " " : ", ") << link.counts[i].first << ' ' << link.counts[i].second;
    o << '\n';
    if (!link.last_message.empty()) o << "  its last message: " << link.last_message << '\n';
  }
  if (force) {
    std::snprintf(line, sizeof line,
                  "  netft: %ld records, %ld lost, %ld reordered, %ld malformed, %ld status "
                  "errors, %ld out of range, %ld foreign, %ld restarts, %ld start requests\n",
                  force->records, force->lost, force->reordered, force->malformed,
                  force->status_errors, force_out_of_range, force->foreign, force->restarts,
                  force->start_requests);
    o << line;
  }
  if (tracker) {
    std::snprintf(line, sizeof line,
                  "  tracker: %ld frames, %ld malformed, %ld reordered, %ld restarts, %ld unknown "
                  "person, %ld foreign, %ld oversized, %ld identity jumps, %ld unknown pushes\n",
                  tracker->accepted, tracker->malformed, tracker->reordered, tracker->restarts,
                  person_unknown, tracker->foreign, tracker->oversized, identity_jumps,
                  unknown_pushes);
    o << line;
  }
  o << "  faults:";
  for_each_fault(faults, [&](const char* name, long count) { o << ' ' << name << ' ' << count; });
  std::snprintf(line, sizeof line, "; %ld transitions\n", transitions);
  o << line;
  std::snprintf(line, sizeof line, "  real time: SCHED_FIFO %s, memory locked %s\n",
                realtime.fifo ? "yes" : "no", realtime.locked ? "yes" : "no");
  o << line;
  return o.str();
}

}  // namespace dangerfield::cell
