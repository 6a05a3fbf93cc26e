"""environment.yml and pyproject.toml name the same packages; the README's quick start holds."""
import re
try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
CONDA_NAMES = {"pin": "pinocchio", "pyyaml": "pyyaml"}   # PyPI name -> conda-forge name


def _name(req):
    return re.split(r"[<>=!~\[; ]", req.strip(), maxsplit=1)[0].lower().replace("_", "-")


def test_environment_yml_agrees_with_pyproject():
    py = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    pip_names = {_name(r) for r in py["dependencies"]}
    for extra in py["optional-dependencies"].values():
        pip_names |= {_name(r) for r in extra}
    expected = {CONDA_NAMES.get(n, n) for n in pip_names}
    env = yaml.safe_load((ROOT / "environment.yml").read_text())
    conda = set()
    for dep in env["dependencies"]:
        if isinstance(dep, str):
            conda.add(_name(dep))
        else:                                   # a pip: sub-list
            conda |= {CONDA_NAMES.get(_name(d), _name(d)) for d in dep.get("pip", [])}
    conda -= {"python", "pip"}
    assert conda == expected, (f"only in environment.yml: {sorted(conda - expected)}; "
                               f"only in pyproject.toml: {sorted(expected - conda)}")
    assert "conda-forge" in env["channels"]


def test_version_floors_agree():
    py = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    reqs = list(py["dependencies"]) + [r for e in py["optional-dependencies"].values() for r in e]
    floors = {CONDA_NAMES.get(_name(r), _name(r)): r.split(";")[0].split(">=")[1].strip()
              for r in reqs if ">=" in r}
    env = yaml.safe_load((ROOT / "environment.yml").read_text())
    for dep in env["dependencies"]:
        if isinstance(dep, str) and ">=" in dep and _name(dep) in floors:
            assert dep.split(">=")[1] == floors[_name(dep)], dep


def test_quick_start_commands():
    readme = (ROOT / "README.md").read_text()
    assert "make lab" in readme and "make test" in readme
    ci = (ROOT / ".ci" / "run").read_text()
    assert "make test" in ci
    mk = (ROOT / "Makefile").read_text()
    assert re.search(r"^lab:", mk, re.M) and re.search(r"^test:", mk, re.M)
    assert "00-start-here.ipynb" in mk
    scripts = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"]
    assert scripts["lelib"] == "lelib.cli:main"


def test_license_is_an_spdx_string_with_a_setuptools_that_reads_it():
    """``project.license`` as a table is deprecated by setuptools (PEP 639): the SPDX string,
    which setuptools reads from version 77 on, installs without a deprecation warning."""
    data = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert data["project"]["license"] == "MIT"
    floors = [r for r in data["build-system"]["requires"] if _name(r) == "setuptools"]
    assert floors and int(floors[0].split(">=")[1].split(".")[0]) >= 77, floors
