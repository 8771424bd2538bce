"""The build of `pip install .` (pyproject.toml): the extension and the package
come from the project's own CMake build, as `make build` makes them, with the
data (robots, scenarios, scripts) inside the package so the install finds its
own. The version is CMakeLists.txt's project version.

Environment: DANGERFIELD_PIP_BUILD_DIR (default build-pip/ in the source tree,
kept between installs so a second one only relinks), CMAKE_BUILD_PARALLEL_LEVEL
(default: every core).
"""
import os
import re
import shutil
import subprocess
import sys

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

SOURCE = os.path.dirname(os.path.abspath(__file__))
BUILD = os.path.abspath(os.environ.get("DANGERFIELD_PIP_BUILD_DIR", os.path.join(SOURCE, "build-pip")))


def project_version() -> str:
    with open(os.path.join(SOURCE, "CMakeLists.txt"), encoding="utf-8") as f:
        m = re.search(r"project\(dangerfield VERSION ([0-9]+\.[0-9]+\.[0-9]+)", f.read())
    if not m:
        sys.exit("setup.py: CMakeLists.txt has no `project(dangerfield VERSION x.y.z`")
    return m.group(1)


class CMakeExtension(Extension):
    def __init__(self) -> None:
        super().__init__("dangerfield._dangerfield", sources=[])


class CMakeBuild(build_ext):
    """Configures, builds and installs the module into a staging prefix, then
    copies the staged package (module, _config.py, stubs, data) into the wheel."""

    def build_extension(self, ext: Extension) -> None:
        if shutil.which("cmake") is None:
            sys.exit("setup.py: cmake not found; run `make deps` (scripts/install-deps.sh) first")
        build = BUILD
        stage = os.path.join(build, "stage")
        shutil.rmtree(stage, ignore_errors=True)
        jobs = os.environ.get("CMAKE_BUILD_PARALLEL_LEVEL", str(os.cpu_count() or 1))
        # The library, its readers, the simulator and the module: no drivers, CLI or tests.
        subprocess.check_call([
            "cmake", "-S", SOURCE, "-B", build, "-DCMAKE_BUILD_TYPE=Release",
            "-DDANGERFIELD_WITH_DRIVERS=OFF", "-DDANGERFIELD_PYTHON=ON",
            f"-DPython_EXECUTABLE={sys.executable}", f"-DCMAKE_INSTALL_PREFIX={stage}",
            "-DDANGERFIELD_PYTHON_INSTALL_DIR=.", "-DCMAKE_INSTALL_DATADIR=dangerfield/data"])
        subprocess.check_call(["cmake", "--build", build, "-j", jobs])
        subprocess.check_call(["cmake", "--install", build])
        package = os.path.join(stage, "dangerfield")
        target = os.path.dirname(os.path.abspath(self.get_ext_fullpath(ext.name)))
        shutil.copytree(package, target, dirs_exist_ok=True,
                        ignore=shutil.ignore_patterns("__pycache__"))


# setuptools' own build directory beside CMake's, not in build/ (make build's).
setup(version=project_version(), ext_modules=[CMakeExtension()],
      cmdclass={"build_ext": CMakeBuild}, package_data={"dangerfield": ["py.typed", "*.pyi"]},
      options={"build": {"build_base": os.path.join(BUILD, "setuptools")}})
