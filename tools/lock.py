"""Write environment.yml from requirements.lock, so conda users get the versions `make venv`
installs, and requirements-run.lock, the part of requirements.lock that boxpush itself needs
(its `[project] dependencies` and theirs, same pins and hashes), which `make demo` installs
alone on a fresh clone so that the trained teams are on screen in a fraction of the full
install's time.

`make lock` runs uv to re-resolve requirements.lock (hash-pinned, every platform, CPython 3.11+)
from pyproject.toml, then this script. tests/test_lock.py checks that the files agree.
"""

import re
import sys
from pathlib import Path

import tomllib

ROOT = Path(__file__).resolve().parents[1]
PIN = re.compile(r"^([A-Za-z0-9][A-Za-z0-9._-]*(?:\[[^\]]*\])?==[^\s;\\]+)(\s*;\s*[^\\]+?)?\s*\\?$")
HEADER = """\
# Generated from requirements.lock by `make lock` (tools/lock.py): do not edit by hand.
# The same versions as `make venv`, which installs requirements.lock with its hashes; conda
# supplies Python and pip, pip the pinned packages (the versions the committed results and the
# golden battery were computed with), then the project itself, in editable mode.
name: boxpush
channels:
  - conda-forge
dependencies:
  - python=3.11
  - pip
  - pip:
"""


def pins(lock_text: str) -> list[str]:
    """The requirement lines of a uv lock (`name==version` with any marker), without hashes."""
    out = []
    for line in lock_text.splitlines():
        m = PIN.match(line)
        if m:
            out.append(m.group(1) + (f" ;{m.group(2).split(';', 1)[1]}" if m.group(2) else ""))
    return out


RUN_HEADER = """\
# Generated from requirements.lock by `make lock` (tools/lock.py): do not edit by hand.
# The packages boxpush itself needs (pyproject.toml's [project] dependencies and theirs), with
# requirements.lock's pins and hashes: what `make demo` installs on a fresh clone.
"""


def normalized(name: str) -> str:
    """A package name as pip compares them: lower case, runs of '-', '_' and '.' as one '-'."""
    return re.sub(r"[-_.]+", "-", name).lower()


def blocks(lock_text: str) -> list[tuple[str, str, set[str]]]:
    """The entries of a uv lock: (normalized name, the entry's text, the packages it is "via")."""
    out = []
    for block in re.split(r"\n(?=[A-Za-z0-9])", lock_text):
        head = block.split("\n", 1)[0]
        if not PIN.match(head):
            continue
        via = set()
        for line in block.splitlines()[1:]:
            words = line.strip().lstrip("#").strip()
            if words.startswith("via"):
                words = words[3:].strip()
            if words and not words.startswith("--hash"):
                via.add(normalized(words.split(" ")[0]))
        out.append((normalized(head.split("==")[0].split("[")[0]), block.rstrip("\n"), via))
    return out


def runtime_lock(lock_text: str, dependencies: list[str]) -> str:
    """The entries of `lock_text` that `dependencies` (requirement strings) need, and what those
    need in turn (an entry is needed when a needed package is among its "via"), in its order."""
    entries = blocks(lock_text)
    needed = {normalized(re.split(r"[\s<>=!~;\[]", d, maxsplit=1)[0]) for d in dependencies}
    while True:
        more = {name for name, _, via in entries if via & needed} - needed
        if not more:
            break
        needed |= more
    return RUN_HEADER + "\n".join(text for name, text, _ in entries if name in needed) + "\n"


def project_dependencies(pyproject_text: str) -> list[str]:
    """pyproject.toml's `[project] dependencies` and its build system's requirements (the
    editable install of boxpush builds without isolation, from the venv's setuptools)."""
    doc = tomllib.loads(pyproject_text)
    return doc["project"]["dependencies"] + doc["build-system"]["requires"]


def environment_yml(lock_text: str) -> str:
    """environment.yml's text for the pins of `lock_text`."""
    lines = [f'      - "{p.strip()}"' for p in pins(lock_text)]
    return HEADER + "\n".join(lines + ["      - -e ."]) + "\n"


if __name__ == "__main__":
    text = (ROOT / "requirements.lock").read_text()
    if not pins(text):
        sys.exit("tools/lock.py: requirements.lock holds no pinned requirement")
    (ROOT / "environment.yml").write_text(environment_yml(text))
    deps = project_dependencies((ROOT / "pyproject.toml").read_text())
    (ROOT / "requirements-run.lock").write_text(runtime_lock(text, deps))
