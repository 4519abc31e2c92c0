"""Build hooks of the seamctl wheel (the metadata is in pyproject.toml).

A wheel must work outside the repository, so it carries the two files the
tools otherwise find in the checkout: the DBC (``src/protocol/seamctl.dbc``
-> ``seamctl/data/seamctl.dbc``) and the double-precision core library
(``build/lib/libseamctl.so`` -> ``seamctl/lib/libseamctl.so``; run `make`
first). They are copied into the build tree only, never into tools/seamctl,
so an editable install keeps reading the checkout's own files. The library
makes the wheel platform-specific, hence the non-pure distribution.
"""

from __future__ import annotations

import shutil
from pathlib import Path

from setuptools import Distribution, setup
from setuptools.command.build_py import build_py

ROOT = Path(__file__).resolve().parent.parent
#: (file in the repository, its place inside the package)
PACKAGE_FILES = ((ROOT / "src" / "protocol" / "seamctl.dbc", Path("data") / "seamctl.dbc"),
                 (ROOT / "build" / "lib" / "libseamctl.so", Path("lib") / "libseamctl.so"))


class BuildPyWithRepoFiles(build_py):
    """build_py, then the DBC and the core library into the built package."""

    def run(self) -> None:
        super().run()
        if self.editable_mode:
            return
        for src, rel in PACKAGE_FILES:
            if not src.is_file():
                hint = " (run `make` in the repository root first)" if src.suffix == ".so" else ""
                raise SystemExit(f"seamctl wheel: {src} is missing{hint}")
            dst = Path(self.build_lib) / "seamctl" / rel
            dst.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(src, dst)


class BinaryDistribution(Distribution):
    """Carries a native library: the wheel is tagged for this platform."""

    def has_ext_modules(self) -> bool:
        return True


setup(cmdclass={"build_py": BuildPyWithRepoFiles}, distclass=BinaryDistribution)
