"""Write environment.yml from requirements.lock, so conda users get the versions `make venv` installs.

`make lock` runs uv to re-resolve requirements.lock (hash-pinned, every platform, CPython 3.11+)
from pyproject.toml, then this script. tests/test_lock.py checks that the two files agree.
"""

import re
import sys
from pathlib import Path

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


def environment_yml(lock_text: str) -> str:
    """environment.yml's text for the pins of `lock_text`."""
    lines = [f'      - "{p.strip()}"' for p in pins(lock_text)]
    return HEADER + "\n".join(lines + ["      - -e ."]) + "\n"


if __name__ == "__main__":
    text = (ROOT / "requirements.lock").read_text()
    if not pins(text):
        sys.exit("tools/lock.py: requirements.lock holds no pinned requirement")
    (ROOT / "environment.yml").write_text(environment_yml(text))
