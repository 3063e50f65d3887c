"""Package discovery for the layout of docs/architecture.md: the top-level folders envs/,
planners/, policies/, training/ and assets/ are installed as subpackages of ``assemblyzoo``.
Every folder with an ``__init__.py`` below them is found here, so a new subpackage needs no
listing; every folder under assets/ is a data-only package holding its MJCF files. Everything
else about the distribution is in pyproject.toml."""

from pathlib import Path

from setuptools import setup

ROOTS = {
    "assemblyzoo": "assemblyzoo",
    "assemblyzoo.envs": "envs",
    "assemblyzoo.planners": "planners",
    "assemblyzoo.policies": "policies",
    "assemblyzoo.training": "training",
    "assemblyzoo.assets": "assets",
}


#: folders of package data with no ``__init__.py`` (the MJCF of docs/scenes.md), installed as
#: data-only packages so that setuptools knows each one (and warns about none)
DATA_ROOTS = ("assemblyzoo.assets",)


def find_packages() -> list[str]:
    packages = []
    for package, folder in ROOTS.items():
        found = (p.parent for p in Path(folder).rglob("__init__.py"))
        if package in DATA_ROOTS:
            found = (p for p in Path(folder).rglob("*") if p.is_dir())
        for path in sorted({Path(folder), *found}):
            parts = path.relative_to(folder).parts
            if "__pycache__" not in parts:
                packages.append(".".join((package, *parts)))
    return packages


def package_data(packages: list[str]) -> dict[str, list[str]]:
    """The JSON schemas, and every MJCF file of the asset folders."""
    data = {"assemblyzoo": ["schemas/*.json"]}
    data.update({p: ["*.xml"] for p in packages if p.startswith(DATA_ROOTS)})
    return data


PACKAGES = find_packages()
setup(packages=PACKAGES, package_dir=ROOTS, package_data=package_data(PACKAGES))
