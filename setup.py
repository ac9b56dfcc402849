"""Packaging glue pyproject.toml cannot express: ``models/`` is installed as ``tasks.models``."""

from setuptools import find_packages, setup

setup(
    packages=find_packages(include=["toolkit*", "tasks*"]) + ["tasks.models"],
    package_dir={"tasks.models": "models"},
    package_data={
        "tasks.models": ["*/*.xml", "*/*.md", "*/*.stl", "*/*.obj", "*/assets/*", "*/LICENSE"]
    },
)
