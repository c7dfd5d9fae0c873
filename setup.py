"""Build of kinframe's one compiled module, an optional accelerator; everything else is
configured in pyproject.toml.

``kinframe._native`` is built when a C compiler and the Python headers are available. When
they are not, the build prints a warning and kinframe installs without it: every kernel has a
NumPy twin in ``kinframe._accel`` with the same results (``CC=false pip install .`` shows it).
"""

import sys

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext
from setuptools.errors import BaseError, CCompilerError, CompileError

WARNING = """
WARNING: kinframe's optional accelerator kinframe._native was not built:
    {error}
kinframe is installed all the same and gives the same results through its NumPy twins
(kinframe._accel.NATIVE is False), a little slower. To build the accelerator, install a C
compiler and the Python headers (Linux: gcc and python3-dev; macOS: xcode-select --install;
Windows: the Microsoft C++ Build Tools) and reinstall kinframe.
"""


class OptionalBuildExt(build_ext):
    """build_ext that says clearly what a failed build of an optional extension means (the
    build then goes on without it: ``Extension(optional=True)``)."""

    def build_extension(self, ext: Extension) -> None:
        try:
            import numpy  # the build requirement: headers of NumPy's C API

            ext.include_dirs.append(numpy.get_include())
            if self.compiler.compiler_type != "msvc":
                # No fused multiply-adds: the same bits as the NumPy twins on every platform.
                ext.extra_compile_args += ["-O2", "-ffp-contract=off"]
            super().build_extension(ext)
        except (BaseError, CCompilerError, ImportError) as exc:
            if not ext.optional:
                raise
            error = str(exc).strip() or type(exc).__name__
            sys.stderr.write(
                WARNING.format(error=error if len(error) < 300 else error[:297] + "...")
            )
            if isinstance(exc, ImportError):  # no NumPy at build time: a failed build too
                raise CompileError(str(exc)) from exc
            raise


setup(
    ext_modules=[Extension("kinframe._native", ["kinframe/_native.c"], optional=True)],
    cmdclass={"build_ext": OptionalBuildExt},
)
