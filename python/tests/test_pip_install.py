# `pip install --no-build-isolation .` into a fresh venv that sees the system's
# packages (docs/python.md): offline, with Debian's setuptools, the package
# then imports from anywhere with its own data, its version is the metadata's,
# its stubs are in, and a run equals the build tree's.
import json
import os
import subprocess
import sys

import dangerfield as df
from conftest import SOURCE


def test_pip_install_into_a_fresh_venv(tmp_path):
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", str(venv)], check=True)
    python = str(venv / "bin" / "python")
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "DANGERFIELD_DATA_DIR")}
    # The CMake build beside the test's build tree, kept: a second run relinks only.
    build = os.environ.get("DANGERFIELD_PIP_BUILD_DIR", str(tmp_path / "build"))
    env.update(DANGERFIELD_PIP_BUILD_DIR=build, PIP_NO_INDEX="1", PIP_DISABLE_PIP_VERSION_CHECK="1")
    r = subprocess.run([python, "-m", "pip", "install", "--no-build-isolation", "--no-deps", str(SOURCE)],
                       env=env, cwd=tmp_path, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    probe = """
import importlib.metadata, json, os, dangerfield as df
s, _ = df.run_scenario(os.path.join(df.data_dir(), "scenarios", "head_on.yaml"), log=False)
package = os.path.dirname(df.__file__)
print(json.dumps({"file": df.__file__, "version": df.__version__,
                  "metadata": importlib.metadata.version("dangerfield"), "data": df.data_dir(),
                  "stubs": sorted(f for f in os.listdir(package) if f.endswith((".pyi", ".typed"))),
                  "summary": s}))
"""
    r = subprocess.run([python, "-c", probe], env=env, cwd=tmp_path, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    got = json.loads(r.stdout)
    assert got["file"].startswith(str(venv)) and got["data"].startswith(str(venv))
    assert got["version"] == got["metadata"] == df.__version__
    assert got["stubs"] == ["_dangerfield.pyi", "py.typed"]
    here, _ = df.run_scenario(str(SOURCE / "scenarios" / "head_on.yaml"), log=False)
    keep = lambda s: {k: v for k, v in s.items() if "compute" not in k and k != "file"}
    assert keep(got["summary"]) == keep(here)
