# SPDX-License-Identifier: MIT
"""Builds the extension through the project's CMake (one build definition, see pyproject.toml)."""
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = Path(__file__).resolve().parent


class CMakeExtension(Extension):
    def __init__(self, name):
        super().__init__(name, sources=[])


class CMakeBuild(build_ext):
    def build_extension(self, ext):
        build_dir = Path(self.build_temp).resolve() / "cmake"
        build_dir.mkdir(parents=True, exist_ok=True)
        args = [
            "-DCMAKE_BUILD_TYPE=Release",
            "-DDUALMOTOR_BUILD_PYTHON=ON",
            "-DDUALMOTOR_BUILD_TESTS=OFF",
            "-DDUALMOTOR_BUILD_BENCHMARKS=OFF",
            "-DDUALMOTOR_BUILD_EXAMPLES=OFF",
            "-DDUALMOTOR_BUILD_DOCS=OFF",
            "-DDUALMOTOR_BUILD_CLI=OFF",
            f"-DPython_EXECUTABLE={sys.executable}",
        ]
        try:
            import pybind11

            args.append(f"-Dpybind11_DIR={pybind11.get_cmake_dir()}")
        except ImportError:
            pass
        if shutil.which("ninja"):
            args += ["-G", "Ninja"]
        subprocess.run(["cmake", "-S", str(ROOT), "-B", str(build_dir), *args], check=True)
        jobs = str(os.cpu_count() or 2)
        subprocess.run(
            ["cmake", "--build", str(build_dir), "--target", "dualmotor_python", "-j", jobs],
            check=True,
        )
        with tempfile.TemporaryDirectory() as prefix:
            subprocess.run(
                ["cmake", "--install", str(build_dir), "--component", "python", "--prefix", prefix],
                check=True,
            )
            built = Path(prefix) / "python" / "dualmotor"
            target = Path(self.get_ext_fullpath(ext.name)).resolve()
            target.parent.mkdir(parents=True, exist_ok=True)
            for f in built.iterdir():
                # The extension and its stubs, generated at build time (not in the source tree).
                if f.name.startswith("_dualmotor") and f.suffix in (".so", ".pyd"):
                    shutil.copy2(f, target)
                elif f.name == "_dualmotor.pyi":
                    shutil.copy2(f, target.parent / f.name)


setup(ext_modules=[CMakeExtension("dualmotor._dualmotor")], cmdclass={"build_ext": CMakeBuild})
