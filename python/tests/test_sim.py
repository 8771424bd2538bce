# The simulator and the campaigns from Python: run_scenario equals `dangerfield
# sim` (summary.json bit for bit, log.csv's columns at its printed precision),
# a dict scenario equals its file, campaigns run with a progress callback and
# load into arrays equal to the CLI's results.
import csv
import json
import math
import subprocess

import numpy as np
import pytest
import yaml

import dangerfield as df


def printf_g(value, fmt):
    text = fmt % value
    return {"nan": "nan", "inf": "inf", "-inf": "-inf"}.get(text, text)


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    import os
    cli = os.environ["DANGERFIELD_CLI"]
    from conftest import SOURCE
    scenario = SOURCE / "tests" / "data" / "scenarios" / "machine_tending_short.yaml"
    out = tmp_path_factory.mktemp("sim")
    subprocess.run([cli, "sim", str(scenario), "--out", str(out), "--no-figures", "--no-replay"],
                   check=True, capture_output=True)
    summary, log = df.run_scenario(str(scenario))
    return scenario, out, summary, log


def test_run_scenario_equals_the_clis_summary_bit_for_bit(short_run):
    _, out, summary, _ = short_run
    cli = json.loads((out / "summary.json").read_text())
    # Wall times differ between runs; everything else is the same run.
    for s in (cli, summary):
        s.pop("compute_us")
    assert summary == cli
    assert summary["task_done"] and summary["cycles_completed"] == 3
    assert summary["cycle_time_loss_s"] is not None


def test_the_log_columns_are_log_csvs(short_run):
    _, out, _, log = short_run
    with open(out / "log.csv", newline="") as f:
        rows = list(csv.reader(f))
    header, rows = rows[0], rows[1:]
    assert set(header) <= set(log) and set(log) - set(header) == {"compute_us"}
    n = len(rows)
    assert all(len(v) == n for v in log.values())
    assert log["q1"].dtype == np.float64 and log["cycle"].dtype.kind == "i"
    for j, column in enumerate(header):
        values = log[column]
        for i in range(0, n, 37):  # every 37th row of each column
            v = values[i]
            if column == "state":
                assert v == rows[i][j]
            elif column in ("cycle", "waypoint", "nearest_person", "ssm_person"):
                assert str(v) == rows[i][j]
            else:
                assert printf_g(v, csv_text_format(column)) == rows[i][j], (column, i)


def csv_text_format(column):
    if column == "t":
        return "%.3f"
    if column in ("tool_x", "tool_y", "tool_z"):
        return "%.6f"
    if column[0] == "q" and column != "q":
        return "%.9g"
    return "%.6g"


def test_a_dict_scenario_equals_its_file(short_run):
    scenario, _, summary, log = short_run
    as_dict = yaml.safe_load(scenario.read_text())
    s2, log2 = df.run_scenario(as_dict, base_dir=str(scenario.parent))
    for s in (s2, summary):
        s.pop("compute_us", None)
        s.pop("file")
    assert s2 == summary
    for k in log:
        if k != "compute_us":
            np.testing.assert_array_equal(log2[k], log[k], err_msg=k)


def test_another_controller_and_no_log():
    from conftest import SOURCE
    scenario = str(SOURCE / "tests" / "data" / "scenarios" / "machine_tending_short.yaml")
    summary, log = df.run_scenario(scenario, controller="ssm", baseline=False, log=False)
    assert log is None and summary["controller"] == "ssm" and summary["cycle_time_loss_s"] is None
    with pytest.raises(df.Error) as e:
        df.run_scenario(scenario, controller="nope")
    assert e.value.key == "controller" and "danger_field" in e.value.expected


def test_scenario_errors_name_file_line_and_key(tmp_path):
    from conftest import SOURCE
    text = (SOURCE / "tests" / "data" / "scenarios" / "machine_tending_short.yaml").read_text()
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace("df_sup: 42.0", "df_sup: -42.0"))
    with pytest.raises(df.ConfigError) as e:
        df.run_scenario(str(bad))
    assert e.value.file == str(bad) and e.value.line > 0 and e.value.key == "supervisor.df_sup"
    as_dict = yaml.safe_load(text)
    as_dict["supervisor"]["df_inff"] = 3.0
    with pytest.raises(df.ConfigError) as e:
        df.run_scenario(as_dict)
    assert e.value.key == "supervisor.df_inff" and "unknown key" in str(e.value)
    as_dict["supervisor"].pop("df_inff")
    as_dict["duration_s"] = object()
    with pytest.raises(TypeError, match="duration_s: expected a number"):
        df.run_scenario(as_dict)


CAMPAIGN = """name: py
scenario: {scenario}
controllers: [danger_field+ssm, ssm]
episodes: 3
seed: 5
duration_s: 20
places: {{pick: [0.31, -0.54], place: [0.23, 0.62]}}
people:
  count: {{choice: [1, 2]}}
  speed_mps: {{uniform: [0.8, 1.6]}}
  goal: {{choice: [pick, place]}}
  stay_s: {{uniform: [1, 3]}}
tracker:
  latency_s: {{uniform: [0.03, 0.2]}}
"""


def children():
    """This process's live child processes (worker processes left behind)."""
    import os
    pid = os.getpid()
    found = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                fields = open(f"/proc/{entry}/stat").read().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid and fields[0] != "Z":
                found.append(int(entry))
    return found


def test_a_campaign_runs_with_progress_and_equals_the_clis(cli, tmp_path):
    from conftest import SOURCE
    path = tmp_path / "c.yaml"
    path.write_text(CAMPAIGN.format(scenario=SOURCE / "tests" / "data" / "scenarios" / "machine_tending_short.yaml"))
    seen = []
    made = df.run_campaign(str(path), str(tmp_path / "py"), jobs=2, progress=seen.append)
    assert made == 6 and len(seen) == 6 and seen[-1]["done"] == 6 and seen[-1]["total"] == 6
    assert set(seen[-1]["bad"]) == {"danger_field+ssm", "ssm"}
    assert df.run_campaign(str(path), str(tmp_path / "py"), jobs=1) == 0  # resumed: nothing left
    subprocess.run([cli, "campaign", str(path), "--out", str(tmp_path / "cli"), "--jobs", "2", "--quiet"],
                   check=True, capture_output=True)
    key = lambda line: (json.loads(line)["episode"], json.loads(line)["controller"])
    py_lines = sorted((tmp_path / "py" / "episodes.jsonl").read_text().splitlines(), key=key)
    cli_lines = sorted((tmp_path / "cli" / "episodes.jsonl").read_text().splitlines(), key=key)
    assert py_lines == cli_lines
    eps = df.load_episodes(str(tmp_path / "py"))
    assert len(eps["episode"]) == 6 and eps["controller"].dtype.kind == "U"
    assert eps["x"].ndim == 2 and eps["x"].shape[0] == 6
    assert eps["done"].dtype == bool
    rows = [json.loads(l) for l in py_lines]
    order = sorted(range(6), key=lambda i: (eps["episode"][i], eps["controller"][i]))
    for i, row in zip(order, rows):
        assert eps["throughput_cycles_per_h"][i] == row["throughput_cycles_per_h"]
        m = row["min_separation_m"]
        assert (math.isnan(eps["min_separation_m"][i]) if m is None else eps["min_separation_m"][i] == m)
    report = df.campaign_report(str(tmp_path / "py"))
    assert (tmp_path / "py" / "report.html").exists() and "controllers" in json.dumps(report)
    # Interrupted by its callback: the workers are reaped, the runs made kept, the rest resumed.
    class Stop(Exception):
        pass

    def stop_after_two(p):
        if p["done"] - p["resumed"] >= 2:
            raise Stop()

    with pytest.raises(Stop):
        df.run_campaign(str(path), str(tmp_path / "stopped"), jobs=2, progress=stop_after_two)
    assert children() == []
    kept = (tmp_path / "stopped" / "episodes.jsonl").read_text().splitlines()
    assert 2 <= len(kept) < 6
    assert df.run_campaign(str(path), str(tmp_path / "stopped"), jobs=2) == 6 - len(kept)
    resumed = sorted((tmp_path / "stopped" / "episodes.jsonl").read_text().splitlines(), key=key)
    assert resumed == cli_lines
    bad = tmp_path / "bad.jsonl"
    bad.write_text('{"episode": 1}\n')
    with pytest.raises(ValueError, match="bad.jsonl:1: expected a run's line"):
        df.load_episodes(str(bad))


def test_a_simulation_stepped_by_hand_is_run_scenarios_run(short_run):
    scenario, _, summary, log = short_run
    sim = df.Simulation(str(scenario))
    assert sim.steps == 0 and sim.t == 0.0 and not sim.finished and sim.state == "STARTING"
    with pytest.raises(df.Error, match="no step yet"):
        sim.record
    assert sim.step() == 1
    first = sim.record
    assert first["t"] == log["t"][0] and first["q1"] == log["q1"][0]
    assert sim.t == pytest.approx(0.004)
    # The parts between steps: the arm is where the log says, at each step.
    for k in range(1, 2000):
        sim.step()
        assert sim.q[0] == log["q1"][k]
    assert sim.state == log["state"][1999] and sim.record["df"] == log["df"][1999]
    assert sim.people_tracked in (0, 1)
    made = sim.step(10**9)  # to the end
    assert sim.finished and sim.step() == 0
    assert sim.steps == 2000 + made == len(log["t"])
    stepped, stepped_log = sim.finish()
    # (Tests before this one took compute_us and file out of the fixture's.)
    for s in (stepped, summary):
        s.pop("compute_us", None)
        s.pop("file", None)
    assert stepped == summary
    for column in ("q1", "df", "separation", "true_separation"):
        np.testing.assert_array_equal(stepped_log[column], log[column])
    with pytest.raises(ValueError, match=r"n: expected 0 to 2\^40, got -1"):
        sim.step(-1)


def test_the_worst_case_search_equals_the_clis(cli, tmp_path):
    from conftest import SOURCE
    path = tmp_path / "c.yaml"
    path.write_text(CAMPAIGN.format(scenario=SOURCE / "tests" / "data" / "scenarios" / "machine_tending_short.yaml"))
    seen = []
    r = df.search_campaign(str(path), objective="worst_separation", controller="ssm", budget=6,
                           seed=3, out=str(tmp_path / "py"), progress=lambda n, best: seen.append((n, best)))
    assert r["evaluations"] == 6 and [n for n, _ in seen] == [1, 2, 3, 4, 5, 6]
    assert r["controller"] == "ssm" and r["objective"] == "worst_separation"
    assert seen[-1][1] == r["best"] == min(b for _, b in seen)
    assert r["best_x"].dtype == np.float64 and r["best_line"]["controller"] == "ssm"
    assert r["best_case"] == str(tmp_path / "py" / "cases" / "search-worst_separation-ssm-best.yaml")
    # The best case replays to its value; the CLI's search finds the same points.
    summary, _ = df.run_scenario(r["best_case"], log=False, baseline=False)
    assert summary["min_separation_m"] == r["best"]
    subprocess.run([cli, "campaign", str(path), "--out", str(tmp_path / "cli"), "--search", "worst_separation",
                    "--controller", "ssm", "--budget", "6", "--search-seed", "3", "--quiet"],
                   check=True, capture_output=True)
    name = "search-worst_separation-ssm.jsonl"
    assert (tmp_path / "py" / name).read_text() == (tmp_path / "cli" / name).read_text()
    # Without out nothing is written and best_case is None.
    quiet = df.search_campaign(str(path), controller="ssm", budget=2)
    assert quiet["best_case"] is None and quiet["evaluations"] == 2
    for kwargs, match in [({"objective": "best"}, "objective: .*worst_separation or worst_ssm_violation"),
                          ({"budget": 0}, "budget: expected 1 to 10000000, got 0"),
                          ({"algorithm": "simplex"}, "algorithm: crs2 or isres, got 'simplex'"),
                          ({"controller": "zone_stop"}, "controller: one of the campaign's controllers")]:
        with pytest.raises(ValueError, match=match):  # df.Error is a ValueError
            df.search_campaign(str(path), **kwargs)


def test_a_stepped_simulation_shows_its_people_true_and_tracked():
    from conftest import SOURCE
    s = df.Simulation(str(SOURCE / "scenarios" / "two_people.yaml"), log=False)
    # Before the first step: no truth yet, but the trackers watched the second before the start.
    assert s.people == [] and len(s.tracked) == 2
    s.step(750)  # 3 s: both walking, both seen
    assert len(s.people) == 20 and all(o.type in ("capsule", "triangle", "sphere") for o in s.people)
    tracked = s.tracked
    assert len(tracked) == s.people_tracked == 2 and sorted(i for i, _ in tracked) == [0, 1]
    for _, body in tracked:
        assert [o.type for o in body].count("sphere") == 1 and len(body) == 10
    # Each tracked head is near a true one (noise and latency apart).
    head_true = [o.geometry["center"] for o in s.people if o.type == "sphere"]
    head_seen = [o.geometry["center"] for _, body in tracked for o in body if o.type == "sphere"]
    for h in head_seen:
        assert min(np.linalg.norm(h - t) for t in head_true) < 0.5
    assert s.people[0].geometry["a"].flags.writeable is False
