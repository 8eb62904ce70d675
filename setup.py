"""Packaging that pyproject.toml cannot say: the grammars live at the top of the source tree, in
grammars/, and are installed inside the package as dsctl/grammars/ (the package dsctl.grammars, data
only). Everything else about the package is in pyproject.toml."""

from setuptools import find_packages, setup

setup(
    packages=[*find_packages(include=["dsctl", "dsctl.*"]), "dsctl.grammars"],
    package_dir={"dsctl.grammars": "grammars"},
    package_data={"dsctl.grammars": ["*.lark"]},
)
