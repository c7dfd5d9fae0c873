"""Build of kinframe's one compiled module; everything else is configured in pyproject.toml."""

import numpy
from setuptools import Extension, setup

setup(
    ext_modules=[
        Extension(
            "kinframe._native",
            ["kinframe/_native.c"],
            include_dirs=[numpy.get_include()],
            extra_compile_args=["-O2"],
        )
    ]
)
