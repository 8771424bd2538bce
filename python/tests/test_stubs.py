# The type stubs: the committed _dangerfield.pyi is what stubgen writes from
# the built extension today, and mypy checks the package, the examples and a
# user's code against it (and catches a wrong argument type).
import os
import subprocess
import sys
import textwrap

import dangerfield as df
from conftest import SOURCE


def mypy(*args, cwd):
    package_root = os.path.dirname(os.path.dirname(df.__file__))
    env = dict(os.environ, MYPYPATH=package_root)
    return subprocess.run([sys.executable, "-m", "mypy", "--no-incremental", "--cache-dir", os.devnull,
                           "--python-executable", sys.executable, *args],
                          cwd=cwd, env=env, capture_output=True, text=True)


def test_the_committed_stubs_are_stubgens(tmp_path):
    out = tmp_path / "_dangerfield.pyi"
    subprocess.run([sys.executable, str(SOURCE / "scripts" / "make_python_stubs.py"), str(out)],
                   check=True)
    committed = (SOURCE / "python" / "dangerfield" / "_dangerfield.pyi").read_text()
    assert out.read_text() == committed, \
        "python/dangerfield/_dangerfield.pyi is out of date: run scripts/make_python_stubs.py"
    package = os.path.dirname(df.__file__)
    assert os.path.isfile(os.path.join(package, "py.typed"))
    assert open(os.path.join(package, "_dangerfield.pyi")).read() == committed


def test_mypy_checks_the_package_and_the_examples(tmp_path):
    r = mypy("-p", "dangerfield", cwd=tmp_path)
    assert r.returncode == 0, r.stdout + r.stderr
    examples = sorted(str(p) for p in (SOURCE / "examples" / "python").glob("*.py"))
    # Debian's matplotlib 3.6 and PyYAML 6.0 ship no type information (PyYAML's
    # stubs, types-PyYAML, are not a Debian package): those modules only are unchecked.
    config = tmp_path / "mypy.ini"
    config.write_text("[mypy]\n[mypy-matplotlib.*]\nignore_missing_imports = True\n"
                      "[mypy-yaml.*]\nignore_missing_imports = True\n")
    r = mypy("--config-file", str(config), *examples, cwd=tmp_path)
    assert r.returncode == 0, r.stdout + r.stderr


def test_mypy_sees_the_signatures(tmp_path):
    user = tmp_path / "user.py"
    user.write_text(textwrap.dedent("""\
        import numpy as np
        import numpy.typing as npt
        import dangerfield as df

        robot: df.Robot = df.load_robot("irb140")
        field = df.DangerField(robot, {"k2": 0.25})
        r = field.evaluate(np.zeros(6), qd=[0.1] * 6, obstacles=[df.Sphere([1, 0, 1], 0.1)])
        grad: npt.NDArray[np.float64] = r.grad_sdf_q
        sdf, ddf = field.field_at(np.zeros(6), None, np.zeros((4, 3)))
        summary, log = df.run_scenario("scenarios/machine_tending.yaml", log=False)
        version: str = df.__version__
        try:
            df.load_robot("nope")
        except df.ConfigError as e:
            line: int = e.line
        """))
    r = mypy("--strict", str(user), cwd=tmp_path)
    assert r.returncode == 0, r.stdout + r.stderr
    user.write_text("import dangerfield as df\ndf.load_robot(5)\ndf.Sphere([0, 0, 0], 'big')\n")
    r = mypy(str(user), cwd=tmp_path)
    assert r.returncode == 1
    assert 'Argument 1 to "load_robot" has incompatible type "int"' in r.stdout, r.stdout
    assert 'Argument 2 to "Sphere" has incompatible type "str"' in r.stdout, r.stdout
