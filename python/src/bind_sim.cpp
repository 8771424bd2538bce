// The simulator and the campaigns from Python: a run's summary as a dict and
// its log as numpy columns (no CSV round trip), campaigns with a progress
// callback.
#include <pybind11/functional.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <limits>

#include "common.hpp"
#include "dangerfield/error.hpp"
#include "dangerfield/sim/campaign.hpp"
#include "dangerfield/sim/simulator.hpp"

namespace dangerfield::python {

namespace {

namespace fs = std::filesystem;

sim::Scenario scenario_of(py::handle scenario, const std::string& base_dir) {
  if (py::isinstance<py::str>(scenario) ||
      py::isinstance(scenario, py::module_::import("os").attr("PathLike")))
    return sim::load_scenario(py::str(scenario).cast<std::string>());
  // A dict: its relative files are relative to base_dir (default: the working directory).
  const fs::path dir = base_dir.empty() ? fs::current_path() : fs::path(base_dir);
  return sim::parse_scenario(yaml_text(scenario, "scenario"), (dir / "<dict>").string());
}

// log.csv's columns (docs/formats.md) as arrays, cycle and waypoint 1-based as there.
py::dict log_columns(const RobotModel& model, const std::vector<sim::CycleRecord>& records) {
  const auto n = static_cast<py::ssize_t>(records.size());
  py::dict d;
  const auto column = [&](const char* name, auto get) {
    Array a = new_array({n});
    double* p = a.mutable_data();
    for (py::ssize_t i = 0; i < n; ++i) p[i] = get(records[static_cast<std::size_t>(i)]);
    d[name] = a;
  };
  const auto int_column = [&](const char* name, auto get) {
    py::array_t<int> a(n);
    int* p = a.mutable_data();
    for (py::ssize_t i = 0; i < n; ++i) p[i] = get(records[static_cast<std::size_t>(i)]);
    d[name] = a;
  };
  column("t", [](const sim::CycleRecord& r) { return r.t; });
  py::list states;
  for (const sim::CycleRecord& r : records) states.append(to_string(r.state));
  d["state"] = py::module_::import("numpy").attr("array")(states);
  column("gamma", [](const sim::CycleRecord& r) { return r.gamma; });
  int_column("cycle", [](const sim::CycleRecord& r) { return r.cycle + 1; });
  int_column("waypoint", [](const sim::CycleRecord& r) { return r.waypoint + 1; });
  for (const auto& [what, member] :
       {std::pair{"q", &sim::CycleRecord::q}, std::pair{"qd", &sim::CycleRecord::qd},
        std::pair{"q_ref", &sim::CycleRecord::q_ref}})
    for (int k = 0; k < model.dof(); ++k)
      column((std::string(what) + std::to_string(k + 1)).c_str(),
             [member = member, k](const sim::CycleRecord& r) { return (r.*member)[k]; });
  for (int k = 0; k < 3; ++k)
    column((std::string("tool_") + "xyz"[k]).c_str(),
           [k](const sim::CycleRecord& r) { return r.tool[k]; });
  column("tool_speed", [](const sim::CycleRecord& r) { return r.tool_speed; });
  column("sdf", [](const sim::CycleRecord& r) { return r.sdf; });
  column("ddf", [](const sim::CycleRecord& r) { return r.ddf; });
  column("df", [](const sim::CycleRecord& r) { return r.df; });
  column("clearance", [](const sim::CycleRecord& r) { return r.clearance; });
  column("tracked_clearance", [](const sim::CycleRecord& r) { return r.tracked_clearance; });
  column("person_age", [](const sim::CycleRecord& r) { return r.person_age_s; });
  for (int k = 0; k < 3; ++k)
    column((std::string("force_") + "xyz"[k]).c_str(),
           [k](const sim::CycleRecord& r) { return r.force[k]; });
  column("static_clearance", [](const sim::CycleRecord& r) { return r.static_clearance; });
  column("separation", [](const sim::CycleRecord& r) { return r.separation; });
  column("ssm_required", [](const sim::CycleRecord& r) { return r.ssm_required; });
  column("ssm_margin", [](const sim::CycleRecord& r) { return r.ssm_margin; });
  column("speed_scale", [](const sim::CycleRecord& r) { return r.speed_scale; });
  int_column("nearest_person", [](const sim::CycleRecord& r) { return r.nearest_person; });
  int_column("ssm_person", [](const sim::CycleRecord& r) { return r.ssm_person; });
  column("true_separation", [](const sim::CycleRecord& r) { return r.true_separation; });
  column("true_ssm_required", [](const sim::CycleRecord& r) { return r.true_ssm_required; });
  column("true_ssm_margin", [](const sim::CycleRecord& r) { return r.true_ssm_margin; });
  column("compute_us", [](const sim::CycleRecord& r) { return r.compute_us; });
  return d;
}

py::object json_object(const std::string& text) {
  return py::module_::import("json").attr("loads")(text);
}

void bind_run_scenario(py::module_& m) {
  m.def(
      "run_scenario",
      [](ScenarioArg scenario, const std::string& controller, bool baseline, bool log,
         const std::string& base_dir) {
        const sim::Scenario sc = sim::with_controller(scenario_of(scenario, base_dir), controller);
        const RobotModel& model = *sc.model;
        sim::RunOptions options;
        options.keep_records = log;
        sim::SimResult result;
        {
          py::gil_scoped_release release;
          result = sim::run_scenario(sc, options);
          if (baseline) sim::add_cycle_time_loss(sc, result.summary);
        }
        py::object summary = json_object(sim::summary_json(model, sc, result).dump());
        if (!log) return RunResult(py::make_tuple(summary, py::none()));
        return RunResult(py::make_tuple(summary, log_columns(model, result.records)));
      },
      py::arg("scenario"), py::arg("controller") = "", py::arg("baseline") = true,
      py::arg("log") = true, py::arg("base_dir") = "",
      "Runs a scenario (a file, or a dict of its keys, its relative files under base_dir or the "
      "working directory) as `dangerfield sim` does: returns (summary, log), the summary as "
      "summary.json's dict (with cycle_time_loss_s from a run with nobody if baseline) and the "
      "log as a dict of numpy columns named as log.csv's (plus compute_us), or None without "
      "log. controller: another controller than the scenario's. The GIL is released.");
}

// Primitives as the module's Obstacle objects (no meshes among people).
ObstacleListResult obstacle_list(std::span<const Obstacle> obstacles) {
  py::list out;
  for (const Obstacle& o : obstacles) out.append(py::cast(PyObstacle{o, nullptr}));
  return ObstacleListResult(out);
}

void bind_simulation(py::module_& m) {
  py::class_<sim::Simulation>(
      m, "Simulation",
      "A scenario's run one control period at a time (C++ sim::Simulation): each step() moves "
      "the people and their trackers, runs the supervisor, moves the arm after its reference and "
      "measures the truth. The parts can be read between steps; finish() gives what "
      "run_scenario gives.")
      .def(py::init([](ScenarioArg scenario, const std::string& controller, bool log,
                       const std::string& base_dir) {
             const sim::Scenario sc =
                 sim::with_controller(scenario_of(scenario, base_dir), controller);
             sim::RunOptions options;
             options.keep_records = log;
             return std::make_unique<sim::Simulation>(sc, options);
           }),
           py::arg("scenario"), py::arg("controller") = "", py::arg("log") = true,
           py::arg("base_dir") = "",
           "scenario: a file, or a dict of its keys (relative files under base_dir or the working "
           "directory); controller: another controller than the scenario's; log: keep every "
           "cycle for finish()'s log.")
      .def(
          "step",
          [](sim::Simulation& s, const py::int_& n_arg) {
            const long n = long_in(n_arg, "n", 0, 1L << 40, "2^40");
            long made = 0;
            py::gil_scoped_release release;
            while (made < n && s.step()) ++made;
            return made;
          },
          py::arg("n") = 1,
          "Runs n control periods (fewer if the run ends: its duration, or the task done with "
          "end_when_done); returns how many were run. The GIL is released.")
      .def_property_readonly("t", &sim::Simulation::t_s,
                             "The time of the next step (s): steps x period_s.")
      .def_property_readonly("steps", &sim::Simulation::steps, "Periods run so far.")
      .def_property_readonly("finished", &sim::Simulation::finished,
                             "True once the run is over (step() then does nothing more).")
      .def_property_readonly(
          "state", [](const sim::Simulation& s) { return to_string(s.supervisor().state()); },
          "The supervisor's state: STARTING, RUNNING, SUSPENDED, PROTECTIVE_STOP or DONE.")
      .def_property_readonly(
          "q", [](const sim::Simulation& s) { return to_array(s.arm().q()); },
          "The simulated arm's joints (rad), a copy.")
      .def_property_readonly(
          "qd", [](const sim::Simulation& s) { return to_array(s.arm().qd()); },
          "The simulated arm's joint velocities (rad/s), a copy.")
      .def_property_readonly(
          "people_tracked", [](const sim::Simulation& s) { return s.tracks().count(); },
          "How many people the tracks hold now.")
      .def_property_readonly(
          "people",
          [](const sim::Simulation& s) {
            return obstacle_list(s.steps() > 0 ? s.people() : std::span<const Obstacle>{});
          },
          "The people where they truly are after the last step (a recording: as tracked), as "
          "Obstacle primitives (m, base frame), person after person; [] for nobody.")
      .def_property_readonly(
          "tracked",
          [](const sim::Simulation& s) {
            const auto obstacles = s.tracks().obstacles();
            py::list people;
            const int per = s.tracks().primitives_per_person();
            for (std::size_t i = 0; i + static_cast<std::size_t>(per) <= obstacles.size();
                 i += static_cast<std::size_t>(per))
              people.append(py::make_tuple(s.tracks().person_of(static_cast<int>(i)),
                                           obstacle_list(obstacles.subspan(i, per))));
            return TrackedResult(people);
          },
          "What the supervisor sees after the last step, a list with a (tracker id, "
          "primitives) tuple per tracked person, the primitives the Obstacles (m, base frame) "
          "of their last good frame.")
      .def_property_readonly(
          "record",
          [](const sim::Simulation& s) {
            if (s.steps() == 0) throw Error("record", "a step() first: no step yet");
            // The last step's row of the log: each column's one value.
            const py::dict columns = log_columns(s.model(), {s.last()});
            py::dict row;
            for (const auto& [name, column] : columns) row[name] = column.attr("__getitem__")(0);
            return DictResult(row);
          },
          "The last step's record as a dict of log.csv's columns (plus compute_us); a "
          "dangerfield.Error before the first step.")
      .def(
          "finish",
          [](sim::Simulation& s, bool baseline) {
            sim::SimResult result;
            {
              py::gil_scoped_release release;
              result = s.finish();
              if (baseline) sim::add_cycle_time_loss(s.scenario(), result.summary);
            }
            py::object summary =
                json_object(sim::summary_json(s.model(), s.scenario(), result).dump());
            if (result.records.empty()) return RunResult(py::make_tuple(summary, py::none()));
            return RunResult(py::make_tuple(summary, log_columns(s.model(), result.records)));
          },
          py::arg("baseline") = true,
          "Ends the run and returns (summary, log) as run_scenario does (log None without log "
          "or before any step); step() then does nothing. The GIL is released.");
}

// run_campaign's progress: done, total, resumed, elapsed_s, sim_s, bad (per controller).
py::dict progress_dict(const sim::CampaignProgress& p) {
  py::dict d;
  d["done"] = p.done;
  d["total"] = p.total;
  d["resumed"] = p.resumed;
  d["elapsed_s"] = p.elapsed_s;
  d["sim_s"] = p.sim_s;
  py::dict bad;
  for (std::size_t i = 0; i < p.controllers.size(); ++i)
    bad[py::str(p.controllers[i])] =
        py::dict(py::arg("contact") = p.bad[i][0], py::arg("ssm") = p.bad[i][1],
                 py::arg("stop") = p.bad[i][2], py::arg("not_done") = p.bad[i][3]);
  d["bad"] = bad;
  return d;
}

void bind_campaigns(py::module_& m) {
  m.def(
      "run_campaign",
      [](const std::string& campaign_file, const std::string& out, const py::int_& jobs_arg,
         const std::function<void(py::dict)>& progress) {
        const sim::Campaign c = sim::load_campaign(campaign_file);
        sim::CampaignOptions o;
        o.out_dir = out;
        o.jobs = int_in(jobs_arg, "jobs", 0, 1024, "1024 worker processes (0: every core)");
        // After every run: Ctrl-C (or an exception of the callback) ends the
        // campaign there; the runs made are kept, and the next call resumes.
        o.progress = [&progress](const sim::CampaignProgress& p) {
          py::gil_scoped_acquire acquire;
          if (PyErr_CheckSignals() != 0) throw py::error_already_set();
          if (progress) progress(progress_dict(p));
        };
        py::gil_scoped_release release;
        return sim::run_campaign(c, o);
      },
      py::arg("campaign"), py::arg("out"), py::arg("jobs") = 0, py::arg("progress") = nullptr,
      "Runs a campaign file's remaining episodes into the directory out (resumed if it holds "
      "them) in `jobs` worker processes (0: every core), as `dangerfield campaign`. progress "
      "(optional) is called after each run with a dict: done, total, resumed, elapsed_s, sim_s, "
      "bad (per controller: contact, ssm, stop, not_done). Ctrl-C or an exception of progress "
      "stops the workers and propagates; the runs recorded stay, and a second call resumes. "
      "Returns the runs made now.");

  m.def(
      "search_campaign",
      [](const std::string& campaign_file, const std::string& objective,
         const std::string& controller, const py::int_& budget_arg, const std::string& algorithm,
         const py::int_& seed_arg, const std::string& out,
         const std::function<void(long, double)>& progress) {
        const sim::Campaign c = sim::load_campaign(campaign_file);
        sim::SearchOptions o;
        if (!sim::search_objective_from_string(objective, o.objective))
          throw Error("objective",
                      "worst_separation or worst_ssm_violation, got '" + objective + "'");
        const long budget = long_in(budget_arg, "budget", 1, 10000000, "10000000");
        const auto seed = static_cast<std::uint64_t>(
            long_in(seed_arg, "seed", 0, std::numeric_limits<long>::max(), "2^63 - 1"));
        if (algorithm != "crs2" && algorithm != "isres")
          throw Error("algorithm", "crs2 or isres, got '" + algorithm + "'");
        if (!controller.empty()) {
          const auto it = std::find(c.controllers.begin(), c.controllers.end(), controller);
          if (it == c.controllers.end())
            throw Error("controller",
                        "one of the campaign's controllers, got '" + controller + "'");
          o.controller = static_cast<int>(it - c.controllers.begin());
        }
        o.budget = budget;
        o.algorithm = algorithm;
        o.seed = seed;
        o.out_dir = out;
        // After every episode; Ctrl-C (or the callback's exception) ends the search there.
        o.progress = [&progress](long n, double best) {
          py::gil_scoped_acquire acquire;
          if (PyErr_CheckSignals() != 0) throw py::error_already_set();
          if (progress) progress(n, best);
        };
        sim::SearchResult r;
        {
          py::gil_scoped_release release;
          r = sim::search_worst(c, sim::run_baseline(c), o);
          if (!out.empty() && fs::exists(fs::path(out) / "episodes.jsonl"))
            sim::write_campaign_report(out);
        }
        py::dict d;
        d["objective"] = objective;
        d["controller"] = c.controllers[static_cast<std::size_t>(o.controller)];
        d["best_x"] = to_array(VecX(
            Eigen::Map<const VecX>(r.best_x.data(), static_cast<Eigen::Index>(r.best_x.size()))));
        d["best"] = o.objective == sim::SearchObjective::kWorstSeparation ? r.best : -r.best;
        d["evaluations"] = r.evaluations;
        d["best_line"] = r.best_line.empty() ? py::object(py::none()) : json_object(r.best_line);
        d["best_case"] = r.best_case.empty()
                             ? py::object(py::none())
                             : py::object(py::str((fs::path(out) / r.best_case).string()));
        return DictResult(d);
      },
      py::arg("campaign"), py::arg("objective") = "worst_separation", py::arg("controller") = "",
      py::arg("budget") = 200, py::arg("algorithm") = "crs2", py::arg("seed") = 1,
      py::arg("out") = "", py::arg("progress") = nullptr,
      "The worst case of a campaign file's people, searched as `dangerfield campaign --search` "
      "does: NLopt (algorithm crs2 or isres, seeded) over the distributions' box, `budget` "
      "episodes of one controller (default: the campaign's first). objective: "
      "worst_separation (the least separation S, m) or worst_ssm_violation (the time with "
      "S < S_p while moving, s). out (optional): a directory for each evaluation's line "
      "(search-OBJECTIVE-CONTROLLER.jsonl) and the best case's scenario (cases/). progress "
      "(optional) is called after each episode with (evaluations, best so far). Returns a dict: "
      "objective, controller, best (m, or s of S < S_p), best_x (the drawn parameters, "
      "episodes.jsonl's x), evaluations, best_line (its outcome line as a dict), best_case (the "
      "scenario file, None without out). The GIL is released while it runs.");

  m.def(
      "campaign_report",
      [](const std::string& out) {
        std::string text;
        {
          py::gil_scoped_release release;
          text = sim::write_campaign_report(out);
        }
        return DictResult(json_object(text));
      },
      py::arg("out"),
      "Rebuilds out/campaign.json and out/report.html from out/episodes.jsonl; returns "
      "campaign.json as a dict.");
}

}  // namespace

void bind_sim(py::module_& m) {
  bind_run_scenario(m);
  bind_simulation(m);
  bind_campaigns(m);
}

}  // namespace dangerfield::python
