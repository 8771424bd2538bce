# The generator and the supervisor from Python: parameters by the files' keys
# (the same validation and messages), every term of eq. 5, references inside
# the limits, a task run to its end with its transitions.
import numpy as np
import pytest
import yaml

import dangerfield as df
from conftest import SOURCE, cases


def short_config():
    s = yaml.safe_load((SOURCE / "tests" / "data" / "scenarios" / "machine_tending_short.yaml").read_text())
    return {k: s[k] for k in ("period_s", "supervisor", "task", "start_q_deg") if k in s}


def test_the_first_step_returns_the_reset_state_and_the_terms_add_up(rng):
    robot = df.load_robot()
    gen = df.Generator(robot, {"generator": {"beta": 2.0}, "field": {"k2": 0.3}}, max_obstacles=2)
    q0 = np.radians([10, 20, -10, 0, 40, 0])
    assert gen.reset(q0) == "ok" and gen.initialised
    goal = np.radians([-40, 30, 0, 10, 50, 20])
    person = [df.Sphere([0.6, -0.3, 0.9], 0.12), df.Capsule([0.5, -0.4, 0.6], [0.55, -0.3, 1.0], 0.05)]
    out = gen.update(joint_target=goal, obstacles=person)
    assert out.status == "ok"
    np.testing.assert_array_equal(out.q, q0)
    np.testing.assert_array_equal(out.qd, np.zeros(6))
    lo, hi, vmax = robot.lower_limits, robot.upper_limits, robot.velocity_limits
    for _ in range(cases(400)):
        out = gen.update(joint_target=goal, obstacles=person)
        assert out.status == "ok"
        total = out.attraction + out.evasive + out.damping + out.brake + out.external
        np.testing.assert_allclose(out.qdd_requested, total, rtol=1e-12, atol=1e-9)
        assert np.all(out.q >= lo) and np.all(out.q <= hi) and np.all(np.abs(out.qd) <= vmax + 1e-12)
        assert out.df == pytest.approx(out.sdf + out.ddf) or out.df > 0
    assert out.joint_error < np.linalg.norm(goal - q0)


def test_a_joint_goal_is_reached():
    robot = df.load_robot()
    gen = df.Generator(robot)
    gen.reset(np.zeros(6))
    goal = np.radians([30, 10, 5, 0, 20, 0])
    for _ in range(2500):
        out = gen.update(joint_target=goal)
    assert out.joint_error_max < 1e-3 and np.abs(out.qd).max() < 1e-2
    # A slower cruise than the limits allow: |qd| along the line stays below it.
    gen.reset(np.zeros(6))
    fastest = 0.0
    for _ in range(3000):
        out = gen.update(joint_target=goal, joint_speed=0.2)
        fastest = max(fastest, np.linalg.norm(out.qd))
    assert 0.15 < fastest <= 0.2 * 1.05 and out.joint_error_max < 1e-3


def test_generator_inputs_and_config_are_checked():
    robot = df.load_robot()
    with pytest.raises(df.ConfigError) as e:
        df.Generator(robot, {"generator": {"k_pp": 1.0}})
    assert e.value.key == "generator.k_pp"
    with pytest.raises(df.ConfigError) as e:
        df.Generator(robot, {"controller": "ssm"})
    assert e.value.key == "controller"
    gen = df.Generator(robot, {"controller": "danger_field+ssm", "ssm": {"guard_margin_m": 0.05}})
    with pytest.raises(ValueError, match="not initialised"):
        gen.update(joint_target=np.zeros(6))
    assert gen.reset(np.full(6, 10.0)) == "limit infeasible"
    assert gen.reset(np.full(6, np.nan)) == "invalid input"
    gen.reset(np.zeros(6))
    with pytest.raises(ValueError, match=r"joint_target: expected shape \(6,\)"):
        gen.update(joint_target=np.zeros(3))
    with pytest.raises(ValueError, match="target: expected a homogeneous 4x4 pose"):
        gen.update(target=np.ones((4, 4)))
    # Data the generator refuses: a braking step, never a NaN reference.
    out = gen.update(joint_target=np.zeros(6), gamma=-1.0)
    assert out.status == "invalid input" and np.all(np.isfinite(out.q))


def test_the_supervisor_runs_a_task_to_its_end():
    robot = df.load_robot()
    sup = df.Supervisor(robot, short_config())
    q = np.radians(short_config()["start_q_deg"])
    qd = np.zeros(6)
    period = 0.004
    states, transitions = set(), []
    for k in range(40000):
        out = sup.update(k * period, q, qd, obstacles=[], obstacles_age_s=0.0)
        states.add(out.state)
        transitions += out.transitions
        if out.reference_valid:
            q, qd = out.generator.q, out.generator.qd  # a perfect arm
        if out.state == "DONE":
            break
    assert out.state == "DONE" and out.cycles_completed == 3
    assert transitions[0]["reason"] == "started from the measured state"
    assert transitions[-1]["reason"] == "task complete"
    assert sup.faults["invalid_input"] == 0


def test_the_supervisor_stops_on_bad_and_stale_input():
    robot = df.load_robot()
    sup = df.Supervisor(robot, short_config())
    q = np.radians(short_config()["start_q_deg"])
    sup.update(0.0, q, obstacles_age_s=0.0)
    out = sup.update(0.004, q, obstacles=[df.Sphere([0.6, 0, 0.8], 0.1)], obstacles_age_s=5.0)
    assert out.state == "PROTECTIVE_STOP"
    assert out.transitions[-1]["reason"] == "obstacle data older than max_blind_s (unknown person)"
    assert sup.faults["stale_obstacles"] == 1
    with pytest.raises(ValueError, match=r"h_ext: expected shape \(6,\)"):
        sup.update(0.008, q, h_ext=np.zeros(3))
    with pytest.raises(df.ConfigError) as e:
        cfg = short_config()
        cfg["supervisor"]["df_inf"] = 100.0
        df.Supervisor(robot, cfg)
    assert e.value.key.startswith("supervisor")


def test_every_integer_argument_has_a_named_range():
    # However large or negative, an integer argument is a ValueError naming it and its range,
    # never pybind11's "incompatible arguments" or a silent wrap.
    import re
    robot = df.load_robot("irb140")
    scenario = str(SOURCE / "scenarios" / "head_on.yaml")
    campaign = str(SOURCE / "campaigns" / "machine_tending.yaml")
    cases = [
        (lambda: df.Generator(robot, max_obstacles=2**31), "max_obstacles: expected 0 to 1000000, got 2147483648"),
        (lambda: df.Generator(robot, max_static_obstacles=-1), "max_static_obstacles: expected 0 to 1000000, got -1"),
        (lambda: df.Generator(robot, max_cloud_points=2**64), "max_cloud_points: expected 0 to 10^8, got 18446744073709551616"),
        (lambda: df.Supervisor(robot, short_config(), max_obstacles=-5), "max_obstacles: expected 0 to 1000000, got -5"),
        (lambda: df.Supervisor(robot, short_config(), max_cloud_points=10**9), "max_cloud_points: expected 0 to 10^8, got 1000000000"),
        (lambda: df.Supervisor(robot, short_config()).update(0.0, person_primitives=2**40),
         "person_primitives: expected 0 to 1000000, got 1099511627776"),
        (lambda: df.Simulation(scenario).step(2**70), "n: expected 0 to 2^40, got 1180591620717411303424"),
        (lambda: df.Simulation(scenario).step(-1), "n: expected 0 to 2^40, got -1"),
        (lambda: df.run_campaign(campaign, "unused_out", jobs=2**33), "jobs: expected 0 to 1024 worker processes"),
        (lambda: df.search_campaign(campaign, budget=2**70), "budget: expected 1 to 10000000, got 1180591620717411303424"),
        (lambda: df.search_campaign(campaign, seed=-1), r"seed: expected 0 to 2^63 - 1, got -1"),
    ]
    for call, message in cases:
        with pytest.raises(ValueError, match=re.escape(message)):
            call()
    assert df.Generator(robot, max_obstacles=1000000, max_cloud_points=0) is not None
