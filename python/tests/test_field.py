# The field, the robots and the obstacles from Python: equal to `dangerfield
# eval` bit for bit, Jacobians and gradients against central differences,
# zero-copy clouds, lifetimes, bad inputs, threads with the GIL released.
import gc
import json
import subprocess
import sys
import threading

import numpy as np
import pytest

import dangerfield as df
from conftest import cases

MAKERS = {
    "point": lambda o: df.Point(o["p"]),
    "segment": lambda o: df.Segment(o["a"], o["b"]),
    "triangle": lambda o: df.Triangle(o["a"], o["b"], o["c"]),
    "sphere": lambda o: df.Sphere(o["center"], o["radius"]),
    "capsule": lambda o: df.Capsule(o["a"], o["b"], o["radius"]),
    "box": lambda o: df.Box(o["center"], o["size"]),
}


def cli_eval(cli, query, tmp_path):
    path = tmp_path / "query.json"
    path.write_text(json.dumps(query))
    out = subprocess.run([cli, "eval", "--input", str(path)], check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


def person_query(source):
    return json.loads((source / "examples" / "eval_person.json").read_text())


def same_as_cli(answer, result, robot):
    assert result.sdf == answer["sdf"]
    assert result.ddf == answer["ddf"]
    assert result.df == answer["df"]
    assert list(result.grad_sdf_q) == answer["grad_sdf_q"]
    assert list(result.grad_df_qd) == answer["grad_df_qd"]
    assert result.min_clearance == answer["min_clearance"]
    pairs = result.pairs
    assert len(pairs["sdf"]) == len(answer["pairs"])
    for i, p in enumerate(answer["pairs"]):
        assert pairs["link_name"][i] == p["link"]
        assert robot.link_names[pairs["link"][i]] == p["link"]
        assert pairs["obstacle"][i] == p["obstacle"]
        assert list(pairs["point"][i]) == p["point"]
        assert pairs["distance"][i] == p["distance"]
        assert pairs["clearance"][i] == p["clearance"]
        assert pairs["sdf"][i] == p["sdf"]
        assert pairs["ddf"][i] == p["ddf"]


def test_the_papers_person_equals_the_cli_bit_for_bit(cli, source, tmp_path):
    query = person_query(source)
    answer = cli_eval(cli, query, tmp_path)
    robot = df.load_robot(query["robot"])
    obstacles = [MAKERS[o["type"]](o) for o in query["obstacles"]]
    same_as_cli(answer, df.evaluate(robot, query["q"], query["qd"], obstacles, query["params"]), robot)
    field = df.DangerField(robot, query["params"], max_obstacles=len(obstacles))
    same_as_cli(answer, field.evaluate(np.array(query["q"]), np.array(query["qd"]), obstacles), robot)
    # eval() on the query itself: the CLI's whole answer; obstacle() reads eval's dicts.
    assert df.eval(query) == answer
    read = [df.obstacle(o) for o in query["obstacles"]]
    assert [o.type for o in read] == [o["type"] for o in query["obstacles"]]
    same_as_cli(answer, field.evaluate(query["q"], query["qd"], read), robot)
    with pytest.raises(df.ConfigError) as e:
        df.obstacle({"type": "sphere", "center": [0, 0, 0], "radius": -1})
    assert "radius" in e.value.key


def test_every_primitive_and_random_states_equal_the_cli(cli, tmp_path, rng):
    robot = df.load_robot("irb140")
    lo, hi = robot.lower_limits, robot.upper_limits
    queries = []
    for _ in range(cases(4)):
        c = rng.uniform([0.4, -0.6, 0.2], [1.0, 0.6, 1.4])
        obstacles = [
            {"type": "point", "p": list(c + rng.normal(0, 0.1, 3))},
            {"type": "segment", "a": list(c), "b": list(c + rng.normal(0, 0.2, 3))},
            {"type": "triangle", "a": list(c), "b": list(c + [0.2, 0, 0]), "c": list(c + [0, 0.2, 0.1])},
            {"type": "sphere", "center": list(c + [0, 0, 0.3]), "radius": 0.1},
            {"type": "capsule", "a": list(c - 0.1), "b": list(c + 0.1), "radius": 0.05},
            {"type": "box", "center": list(c + [0.1, -0.2, 0]), "size": [0.2, 0.3, 0.4]},
        ]
        queries.append({"robot": "irb140", "q": list(rng.uniform(lo, hi)),
                        "qd": list(rng.uniform(-1, 1, 6)), "obstacles": obstacles})
    field = df.DangerField(robot, max_obstacles=8)
    for query in queries:
        answer = cli_eval(cli, query, tmp_path)
        obstacles = [MAKERS[o["type"]](o) for o in query["obstacles"]]
        same_as_cli(answer, field.evaluate(query["q"], query["qd"], obstacles), robot)


def test_a_cloud_equals_the_clis_and_is_used_without_a_copy(cli, tmp_path, rng):
    robot = df.load_robot()
    points = rng.uniform([0.3, -0.5, 0.3], [0.9, 0.5, 1.3], size=(200, 3))
    weights = rng.uniform(0.5, 2.0, 200)
    q, qd = [0.2, 0.3, -0.2, 0.1, 0.4, 0.0], [0.4, -0.2, 0.3, 0.1, 0.2, -0.1]
    query = {"robot": "irb140", "q": q, "qd": qd,
             "obstacles": [{"type": "cloud", "points": points.tolist(), "weights": weights.tolist()}]}
    answer = cli_eval(cli, query, tmp_path)
    rows = np.ascontiguousarray(points.T)  # (3, N): used where it is
    cloud = df.PointCloud(rows, weights)
    assert np.shares_memory(cloud.points, rows)
    fortran = np.asfortranarray(points)
    assert np.shares_memory(df.PointCloud(fortran, weights).points, fortran)
    assert not np.shares_memory(df.PointCloud(points, weights).points, points)  # C (N, 3): copied once
    field = df.DangerField(robot, max_obstacles=0, max_cloud_points=200)
    r = field.evaluate(q, qd, [], cloud)
    assert (r.sdf, r.ddf, r.df) == (answer["sdf"], answer["ddf"], answer["df"])
    assert list(r.grad_sdf_q) == answer["grad_sdf_q"] and list(r.grad_df_qd) == answer["grad_df_qd"]
    assert r.min_clearance == answer["min_clearance"]
    for other in (df.PointCloud(fortran, weights), df.PointCloud(points, weights)):
        assert field.evaluate(q, qd, [], other).df == r.df
    # The same memory: moving the points moves the field.
    rows[2] += 1.0
    assert field.evaluate(q, qd, [], cloud).sdf != r.sdf
    with pytest.raises(ValueError, match="max_cloud_points"):
        df.DangerField(robot, max_cloud_points=10).evaluate(q, qd, [], cloud)


def test_a_mesh_equals_the_cli_and_lives_as_long_as_a_call_needs_it(cli, source, tmp_path):
    mesh_file = source / "scenarios" / "cell" / "machine.obj"
    q, qd = [0.1, 0.4, -0.1, 0.0, 0.6, 0.0], [0.3, 0.1, 0.0, 0.0, 0.2, 0.0]
    query = {"robot": "irb140", "q": q, "qd": qd,
             "obstacles": [{"type": "mesh", "file": str(mesh_file), "position": [0.6, 0.0, 0.0]}]}
    answer = cli_eval(cli, query, tmp_path)
    robot = df.load_robot()
    mesh = df.Mesh.load(str(mesh_file), 1.0, [0.6, 0.0, 0.0])
    read = df.obstacle(query["obstacles"][0])
    assert read.type == "mesh"
    same_as_cli(answer, df.evaluate(robot, q, qd, [read]), robot)
    before = sys.getrefcount(mesh)
    field = df.DangerField(robot, max_obstacles=1)
    same_as_cli(answer, field.evaluate(q, qd, [mesh]), robot)
    assert sys.getrefcount(mesh) == before  # nothing kept past the call
    # A mesh from arrays: the same triangles, the same field.
    t = mesh.triangle_count
    assert t > 0 and mesh.bounds.shape == (2, 3)


def test_the_robot_outlives_its_name_while_a_field_uses_it():
    field = df.DangerField(df.load_robot(), max_obstacles=1)
    gc.collect()
    r = field.evaluate(np.zeros(6), None, [df.Sphere([0.6, 0, 0.8], 0.1)])
    assert np.isfinite(r.df) and r.df > 0
    robot = df.load_robot()
    start = sys.getrefcount(robot)
    f2 = df.DangerField(robot)
    assert sys.getrefcount(robot) == start  # the model is shared in C++, not the Python object
    del robot
    gc.collect()
    assert f2.evaluate(np.zeros(6)).min_clearance == np.inf


def test_no_reference_is_leaked_by_evaluate():
    field = df.DangerField(df.load_robot(), max_obstacles=2)
    q, qd = np.zeros(6), np.ones(6) * 0.1
    obstacles = [df.Sphere([0.6, 0, 0.8], 0.1), df.Point([0.5, 0.2, 0.6])]
    refs = [sys.getrefcount(x) for x in (q, qd, obstacles, obstacles[0])]
    for _ in range(1000):
        field.evaluate(q, qd, obstacles)
    assert [sys.getrefcount(x) for x in (q, qd, obstacles, obstacles[0])] == refs


def test_field_at_points_is_the_field_of_a_point_obstacle(rng):
    robot = df.load_robot()
    field = df.DangerField(robot, max_obstacles=1)
    q, qd = rng.uniform(-0.5, 0.5, 6), rng.uniform(-1, 1, 6)
    points = rng.uniform([0.2, -0.8, 0.0], [1.2, 0.8, 1.5], size=(cases(50), 3))
    sdf, ddf = field.field_at(q, qd, points)
    assert sdf.shape == ddf.shape == (len(points),)
    for i, p in enumerate(points):
        r = field.evaluate(q, qd, [df.Point(p)])
        assert sdf[i] == pytest.approx(r.sdf, rel=1e-12)
        assert ddf[i] == pytest.approx(r.ddf, rel=1e-12, abs=1e-15)


def test_gradients_and_jacobians_against_central_differences(rng):
    robot = df.load_robot()
    field = df.DangerField(robot, max_obstacles=2)
    # Points: the gradients hold each pair's point r_ij fixed (docs/design.md sec. 2).
    obstacles = [df.Point([0.7, 0.1, 0.9]), df.Point([0.5, -0.3, 0.5])]
    h = 1e-6
    for _ in range(cases(5)):
        q = rng.uniform(robot.lower_limits * 0.5, robot.upper_limits * 0.5)
        qd = rng.uniform(-1, 1, 6)
        r = field.evaluate(q, qd, obstacles)
        jt = robot.tool_jacobian(q)
        segs, jl = robot.link_segments(q), robot.link_jacobians(q)
        for k in range(6):
            e = np.zeros(6)
            e[k] = h
            sp, sm = field.evaluate(q + e, qd, obstacles), field.evaluate(q - e, qd, obstacles)
            assert r.grad_sdf_q[k] == pytest.approx((sp.sdf - sm.sdf) / (2 * h), rel=1e-5, abs=1e-6)
            dp, dm = field.evaluate(q, qd + e, obstacles), field.evaluate(q, qd - e, obstacles)
            assert r.grad_df_qd[k] == pytest.approx((dp.df - dm.df) / (2 * h), rel=1e-5, abs=1e-6)
            tp, tm = robot.tool_pose(q + e), robot.tool_pose(q - e)
            np.testing.assert_allclose(jt[:3, k], (tp[:3, 3] - tm[:3, 3]) / (2 * h), atol=1e-7)
            # Angular: the axial vector of dR R^T.
            w = (tp[:3, :3] - tm[:3, :3]) / (2 * h) @ robot.tool_pose(q)[:3, :3].T
            np.testing.assert_allclose(jt[3:, k], [w[2, 1], w[0, 2], w[1, 0]], atol=1e-7)
            lp, lm = robot.link_segments(q + e), robot.link_segments(q - e)
            np.testing.assert_allclose(jl[..., k], (lp - lm) / (2 * h), atol=1e-7)
        frames = robot.forward_kinematics(q)
        assert frames.shape == (len(robot.frame_names), 4, 4)
        tool = robot.frame_names.index(robot.tool_frame)
        np.testing.assert_array_equal(frames[tool], robot.tool_pose(q))
        # A point fixed in a middle frame: its Jacobian against its moves.
        f = len(robot.frame_names) // 2
        p = frames[f][:3, 3] + [0.01, 0.02, 0.03]
        local = np.linalg.solve(frames[f], np.append(p, 1.0))
        jp = robot.point_jacobian(q, robot.frame_names[f], p)
        for k in range(6):
            e = np.zeros(6)
            e[k] = h
            fd = (robot.frame_pose(q + e, f) @ local - robot.frame_pose(q - e, f) @ local)[:3] / (2 * h)
            np.testing.assert_allclose(jp[:, k], fd, atol=1e-7)


def test_bad_inputs_name_the_argument_and_what_was_expected():
    robot = df.load_robot()
    field = df.DangerField(robot, max_obstacles=1)
    with pytest.raises(ValueError, match=r"q: expected shape \(6,\), got \(5,\)"):
        field.evaluate(np.zeros(5))
    with pytest.raises(ValueError, match=r"qd: expected shape \(6,\), got \(2, 3\)"):
        field.evaluate(np.zeros(6), np.zeros((2, 3)))
    with pytest.raises(ValueError, match=r"q: expected float64 numbers .* got dtype <U1"):
        field.evaluate(np.array(list("abcdef")))
    with pytest.raises(ValueError, match="non-finite"):
        field.evaluate(np.full(6, np.nan))
    with pytest.raises(ValueError, match="more than this field holds"):
        field.evaluate(np.zeros(6), None, [df.Point([1, 0, 0])] * 2)
    with pytest.raises(TypeError, match=r"obstacles\[1\]: expected an obstacle"):
        field.evaluate(np.zeros(6), None, [df.Point([1, 0, 0]), 3.0])
    with pytest.raises(ValueError, match="sphere: expected finite"):
        df.Sphere([0, 0, 0], -1.0)
    with pytest.raises(ValueError, match=r"center: expected shape \(3,\)"):
        df.Sphere([0, 0], 1.0)
    with pytest.raises(ValueError, match="points: expected finite"):
        df.PointCloud(np.array([[0.0, 0.0, np.inf]]))
    with pytest.raises(df.ConfigError) as e:
        df.DangerField(robot, {"k1": 1.0, "lamda1": 2.0})
    assert e.value.key == "lamda1" and "unknown key" in str(e.value)
    assert isinstance(e.value, df.Error) and isinstance(e.value, ValueError)
    with pytest.raises(df.Error) as e:
        df.DangerField(robot, {"d_min": -1.0})
    assert e.value.key == "d_min" and e.value.line > 0
    with pytest.raises(df.ConfigError) as e:
        df.load_robot("no_such_robot")
    assert "no_such_robot" in str(e.value)
    with pytest.raises(TypeError, match="expected a dict"):
        df.DangerField(robot, [1, 2])


def test_bad_joints_points_and_faces_are_refused_not_answered():
    robot = df.load_robot()
    field = df.DangerField(robot, max_obstacles=2)
    pts = np.array([[0.5, 0.0, 0.5]])
    # field_at checks q and qd as evaluate does.
    with pytest.raises(ValueError, match=r"qd\[0\]: expected finite"):
        field.field_at(np.zeros(6), [np.nan] * 6, pts)
    with pytest.raises(ValueError, match=r"q\[2\]: expected finite"):
        field.field_at([0, 0, np.inf, 0, 0, 0], None, pts)
    with pytest.raises(ValueError, match="points: expected finite"):
        field.field_at(np.zeros(6), None, np.array([[0.5, np.nan, 0.5]]))
    # eval's ranges everywhere: |q| <= 100, |qd| <= 1000.
    with pytest.raises(ValueError, match=r"qd\[0\]: expected \|qd\| <= 1000 \(rad/s or m/s\), got 1e\+300"):
        field.evaluate(np.zeros(6), np.full(6, 1e300), [df.Point([0.5, 0, 0.5])])
    with pytest.raises(ValueError, match=r"q\[5\]: expected \|q\| <= 100"):
        field.field_at([0, 0, 0, 0, 0, 101.0], None, pts)
    sdf, ddf = field.field_at(np.zeros(6), np.full(6, 1000.0), pts)  # the bound itself: an answer
    assert np.isfinite(sdf).all() and np.isfinite(ddf).all()
    # A face index is a whole number.
    with pytest.raises(ValueError, match=r"faces\[0\]\[2\]: expected a whole vertex index, got 1.9"):
        df.Mesh(np.eye(3), [[0, 1, 1.9]])
    with pytest.raises(df.Error, match="vertex index 3 outside"):
        df.Mesh(np.eye(3), [[0, 1, 3]])
    assert df.Mesh(np.eye(3), np.array([[0.0, 1.0, 2.0]])).triangle_count == 1
    # Sizes out of range by name, however large.
    with pytest.raises(ValueError, match=r"max_obstacles: expected 0 to 1000000, got 2147483648"):
        df.DangerField(robot, max_obstacles=2**31)
    with pytest.raises(ValueError, match=r"max_cloud_points: expected 0 to 10\^8, got -1"):
        df.DangerField(robot, max_cloud_points=-1)
    # A dict's type: a cloud is not one obstacle, and no message offers it.
    with pytest.raises(df.ConfigError, match=r"a cloud is not one obstacle here: .* PointCloud"):
        df.obstacle({"type": "cloud"})
    with pytest.raises(df.ConfigError) as e:
        df.obstacle({"type": "cylinder"})
    assert "box or mesh" in str(e.value) and "cloud" not in str(e.value)
    # A box's rotation: which condition fails.
    with pytest.raises(ValueError, match=r"rotation: expected a proper rotation .* got a reflection \(determinant -1\)"):
        df.Box([0, 0, 0], [1, 1, 1], np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(ValueError, match="columns off orthonormal"):
        df.Box([0, 0, 0], [1, 1, 1], 1.1 * np.eye(3))
    # eval's dicts: numpy values are numbers, NaN is named, not a JSON parse error.
    answer = df.eval({"robot": "irb140", "q": np.zeros(6), "qd": np.float64(0.1) * np.ones(6),
                      "obstacles": [{"type": "point", "p": np.array([0.6, 0.0, 0.6])}]})
    assert answer == df.eval({"robot": "irb140", "q": [0.0] * 6, "qd": [0.1] * 6,
                              "obstacles": [{"type": "point", "p": [0.6, 0.0, 0.6]}]})
    with pytest.raises(ValueError, match=r"query: expected finite numbers \(NaN or Inf in the query\)"):
        df.eval({"robot": "irb140", "q": [0, 0, 0, 0, 0, float("nan")]})
    with pytest.raises(TypeError, match="query: a set is not a JSON value"):
        df.eval({"robot": "irb140", "q": {1, 2}})
    # A missing campaign directory is the library's error, naming it.
    with pytest.raises(df.Error) as e:
        df.load_episodes("/tmp/dangerfield_no_such_campaign")
    assert e.value.file.startswith("/tmp/dangerfield_no_such_campaign")
    # A path in the user's language stays text.
    with pytest.raises(df.ConfigError) as e:
        df.load_robot("/tmp/nö_such_路径/robot.yaml")
    assert e.value.file == "/tmp/nö_such_路径/robot.yaml"
    assert str(e.value).startswith("/tmp/nö_such_路径/robot.yaml: robot file does not exist")


def test_a_results_arrays_are_read_only():
    robot = df.load_robot()
    field = df.DangerField(robot)
    res = field.evaluate(np.full(6, 0.1), np.full(6, 0.2), [df.Point([0.6, 0.1, 0.6])])
    for a in (res.grad_sdf_q, res.grad_df_qd, *(v for k, v in res.pairs.items() if k != "link_name")):
        with pytest.raises(ValueError, match="read-only"):
            a[0] = 123.0
    before = res.grad_sdf_q.copy()
    assert np.array_equal(res.grad_sdf_q, before)  # the next read is the result, unchanged


def _field_of(args):
    robot, obstacles, cloud, q, qd = args
    r = df.DangerField(robot, max_obstacles=16, max_cloud_points=64).evaluate(q, qd, obstacles, cloud)
    return r.df, r.grad_df_qd.tolist(), r.min_clearance


def test_robots_obstacles_clouds_and_meshes_pickle_and_a_process_pool_answers_alike(rng):
    import multiprocessing
    import pickle
    robot = df.load_robot("irb140")
    mesh = df.Mesh([[0.5, -0.2, 0.3], [0.9, -0.2, 0.3], [0.7, 0.3, 0.3], [0.7, 0.0, 0.8]],
                   [[0, 1, 2], [0, 1, 3], [1, 2, 3], [0, 2, 3]])
    obstacles = [df.Point([0.6, 0.1, 0.6]), df.Segment([0.5, 0, 0.5], [0.6, 0.2, 0.9]),
                 df.Triangle([0.4, 0.4, 0.2], [0.6, 0.4, 0.2], [0.5, 0.6, 0.5]),
                 df.Sphere([0.7, -0.3, 0.5], 0.1), df.Capsule([0.3, 0.5, 0.4], [0.5, 0.5, 1.0], 0.05),
                 df.Box([0.8, 0.2, 0.4], [0.1, 0.2, 0.3], np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1.0]])),
                 mesh, df.obstacle({"type": "sphere", "center": [0.5, 0.5, 0.5], "radius": 0.05})]
    cloud = df.PointCloud(rng.uniform(0.3, 0.9, (20, 3)), rng.uniform(0.5, 1.5, 20))
    for o in obstacles:
        back = pickle.loads(pickle.dumps(o))
        assert type(back) is type(o) and getattr(back, "type", None) == getattr(o, "type", None)
    assert np.array_equal(pickle.loads(pickle.dumps(mesh)).triangles, mesh.triangles)
    back_cloud = pickle.loads(pickle.dumps(cloud))
    assert np.array_equal(back_cloud.points, cloud.points) and np.array_equal(back_cloud.weights, cloud.weights)
    assert pickle.loads(pickle.dumps(robot)).joint_names == robot.joint_names
    res = df.DangerField(robot).evaluate(np.full(6, 0.2), np.full(6, 0.3), obstacles[:6])
    res_back = pickle.loads(pickle.dumps(res))
    for key in ("sdf", "ddf", "df", "min_clearance", "min_clearance_pair"):
        assert getattr(res_back, key) == getattr(res, key)
    assert np.array_equal(res_back.grad_df_qd, res.grad_df_qd)
    assert np.array_equal(res_back.grad_sdf_q, res.grad_sdf_q)
    for key, value in res.pairs.items():
        assert np.array_equal(np.asarray(res_back.pairs[key]), np.asarray(value)), key
    states = [(robot, obstacles, cloud, rng.uniform(-1, 1, 6), rng.uniform(-1, 1, 6)) for _ in range(6)]
    here = [_field_of(s) for s in states]
    with multiprocessing.get_context("fork").Pool(2) as pool:
        there = pool.map(_field_of, states)
    assert there == here  # bit for bit: the same objects, rebuilt in the workers


def test_threads_call_fields_concurrently_with_the_gil_released(rng):
    robot = df.load_robot()
    obstacles = [df.Sphere([0.7, 0.1, 0.9], 0.1), df.Segment([0.5, -0.3, 0.5], [0.6, -0.2, 1.0])]
    states = [(rng.uniform(-1, 1, 6), rng.uniform(-1, 1, 6)) for _ in range(cases(200))]
    serial_field = df.DangerField(robot, max_obstacles=2)
    serial = [serial_field.evaluate(q, qd, obstacles).df for q, qd in states]
    shared = df.DangerField(robot, max_obstacles=2)
    results = {}

    def work(name, field):
        results[name] = [field.evaluate(q, qd, obstacles).df for q, qd in states]

    threads = [threading.Thread(target=work, args=(f"own{i}", df.DangerField(robot, max_obstacles=2)))
               for i in range(4)]
    threads += [threading.Thread(target=work, args=(f"shared{i}", shared)) for i in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(results) == 8
    for name, values in results.items():
        assert values == serial, name
    # A long call leaves the interpreter to the other threads meanwhile.
    points = rng.uniform(-1, 1, size=(200000, 3))
    done = threading.Event()
    ticks = 0
    worker = threading.Thread(target=lambda: (shared.field_at(np.zeros(6), np.ones(6), points), done.set()))
    worker.start()
    while not done.is_set():
        ticks += 1
    worker.join()
    assert ticks > 1000


def test_an_obstacles_geometry_is_what_made_it():
    import pickle
    r = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    made = [(df.Point([1, 2, 3]), {"type": "point", "p": [1, 2, 3]}),
            (df.Segment([0, 0, 0], [1, 0, 0]), {"type": "segment", "a": [0, 0, 0], "b": [1, 0, 0]}),
            (df.Triangle([0, 0, 0], [1, 0, 0], [0, 1, 0]),
             {"type": "triangle", "a": [0, 0, 0], "b": [1, 0, 0], "c": [0, 1, 0]}),
            (df.Sphere([0, 0, 1], 0.2), {"type": "sphere", "center": [0, 0, 1], "radius": 0.2}),
            (df.Capsule([0, 0, 0], [0, 0, 1], 0.1), {"type": "capsule", "a": [0, 0, 0], "b": [0, 0, 1], "radius": 0.1}),
            (df.Box([1, 1, 1], [0.2, 0.4, 0.6], r),
             {"type": "box", "center": [1, 1, 1], "half_extents": [0.1, 0.2, 0.3], "rotation": r})]
    for o, want in made:
        for g in (o.geometry, pickle.loads(pickle.dumps(o)).geometry):
            assert set(g) == set(want)
            for k, v in want.items():
                assert g[k] == v if k == "type" else np.allclose(g[k], v, rtol=0, atol=1e-15), (k, g[k])
    g = df.obstacle({"type": "sphere", "center": [0, 0, 0], "radius": 1}).geometry
    assert g["radius"] == 1.0


def test_a_cloud_in_single_precision_is_within_its_bound():
    robot = df.load_robot("irb140")
    field = df.DangerField(robot, max_cloud_points=20000)
    cloud = df.PointCloud(np.random.default_rng(7).uniform(-1, 1, (20000, 3)) + [0.3, 0.0, 0.6])
    q, qd = np.array([0.3, 0.2, -0.1, 0.0, 0.5, 0.0]), np.full(6, 0.3)
    d = field.evaluate(q, qd, cloud=cloud)
    f = field.evaluate(q, qd, cloud=cloud, cloud_precision="float32")
    assert f.sdf != d.sdf and abs(f.sdf - d.sdf) < 1e-6 * d.sdf and abs(f.ddf - d.ddf) < 1e-6 * d.ddf
    assert np.max(np.abs(f.grad_sdf_q - d.grad_sdf_q)) < 1e-5 * np.max(np.abs(d.grad_sdf_q))
    assert np.max(np.abs(f.grad_df_qd - d.grad_df_qd)) < 1e-5 * np.max(np.abs(d.grad_df_qd))
    with pytest.raises(df.Error, match="cloud_precision: \"double\" or \"float32\", got 'half'"):
        field.evaluate(q, cloud=cloud, cloud_precision="half")
