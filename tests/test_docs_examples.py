"""Every example of README.md and docs/FORMATS.md runs as written.

- YAML blocks of FORMATS.md load as problem files (``load_problem_text``), unless the line
  right before the block is ``<!-- fragment -->``: then they must parse as YAML (duplicate
  keys refused) and be a mapping.
- JSON blocks parse as a list of Result objects (``Result.from_dict``).
- Shell blocks (bash, sh, shell, console): every ``motionkit`` command (``motionkit`` or
  ``.venv/bin/motionkit``, ``&&``-chains split, comments dropped) runs with this venv's
  console script and must exit 0, the commands of one block in order in one temporary
  directory. The README's commands are written for the checkout's root (its set-up installs
  from there), so the temporary directory links the checkout's ``problems/``; every file the
  commands write lands in the temporary directory.
  Commands that install, run the test suite, the whole comparison or the benchmarks are
  skipped with the reason in ``SKIPPED``; any other command is an error of this test (add a
  rule), never silently ignored.
- Python blocks run in a subprocess (this interpreter) in a temporary directory.

Each example is its own test case, named ``FILE:LINE``, so a failing one says where it is.
"""

from __future__ import annotations

import json
import re
import shlex
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = (ROOT / "README.md", ROOT / "docs" / "FORMATS.md")
FRAGMENT = "<!-- fragment -->"
SHELL = {"bash", "sh", "shell", "console"}
TIMEOUT_S = 600

SKIPPED = {
    "install": "installs packages or creates a venv (the test runs in the installed venv)",
    "pytest": "runs the test suite itself",
    "compare": "runs the whole comparison (tests/test_compare_*.py run compare on small suites)",
    "regress": "re-runs the whole built-in suite (tests/test_regress_library.py runs exactly this)",
    "bench": "benchmarks take minutes (bench/*.py are run by hand)",
    "import-moveit": "reads the MotionBenchMaker data beside the checkout (tests/test_moveit_import.py imports "
                     "a small folder and archive)",
}


@dataclass(frozen=True)
class Block:
    """A fenced code block: its file, the line of its first content line, language, text."""

    file: Path
    line: int
    lang: str
    text: str
    fragment: bool

    @property
    def where(self) -> str:
        return f"{self.file.name}:{self.line}"


def code_blocks(path: Path) -> list[Block]:
    """The fenced blocks of a Markdown file, in order."""
    lines = path.read_text(encoding="utf-8").splitlines()
    blocks, i = [], 0
    while i < len(lines):
        m = re.match(r"^(\s*)(```+|~~~+)\s*([\w+-]*)", lines[i])
        if not m:
            i += 1
            continue
        fence, lang, start = m.group(2), m.group(3).lower(), i + 1
        j = start
        while j < len(lines) and not lines[j].strip().startswith(fence):
            j += 1
        previous = next((lines[k].strip() for k in range(i - 1, -1, -1) if lines[k].strip()), "")
        blocks.append(Block(path, start + 1, lang, "\n".join(lines[start:j]) + "\n", previous == FRAGMENT))
        i = j + 1
    return blocks


@dataclass(frozen=True)
class Command:
    """One command of a shell block: where it is, its words, and why it is skipped (or "")."""

    where: str
    words: tuple[str, ...]
    skip: str
    block: str = ""


UNKNOWN = "unknown"


def _classify(words: list[str]) -> str:
    """The key of ``SKIPPED`` for a command that is not run, "" for a motionkit command to run,
    ``UNKNOWN`` for a command no rule covers (its test case fails)."""
    prog = Path(words[0]).name
    if (prog.startswith("python") and words[1:3] == ["-m", "venv"]) or (
        "install" in words and any(Path(w).name.startswith("pip") for w in words)
    ):
        return "install"
    if prog.startswith("python") and words[1:3] == ["-m", "pytest"]:
        return "pytest"
    if prog.startswith("python") and len(words) > 1 and words[1].startswith("bench/"):
        return "bench"
    if prog == "motionkit" and len(words) > 1 and words[1] in ("compare", "regress", "import-moveit"):
        return words[1]
    if prog == "motionkit":
        return ""
    return UNKNOWN


def shell_commands(block: Block) -> list[Command]:
    """The commands of a shell block (continuation lines joined, ``&&`` chains split)."""
    out = []
    logical, first = "", None
    for n, raw in enumerate(block.text.splitlines()):
        line = raw.rstrip()
        if first is None:
            first = block.line + n
        if line.endswith("\\"):
            logical += line[:-1] + " "
            continue
        logical += line
        text = logical.strip()
        where = f"{block.file.name}:{first}"
        logical, first = "", None
        if text.startswith("$ "):
            text = text[2:]
        words = shlex.split(text, comments=True)
        chain: list[list[str]] = [[]]
        for w in words:
            if w == "&&":
                chain.append([])
            else:
                chain[-1].append(w)
        for cmd in chain:
            if cmd:
                out.append(Command(where, tuple(cmd), _classify(cmd), block.where))
    return out


def _blocks(*langs: str, fragments: bool | None = None) -> list[Block]:
    return [
        b for path in DOCS for b in code_blocks(path)
        if b.lang in langs and (fragments is None or b.fragment == fragments)
    ]


def _commands() -> list[Command]:
    return [c for b in _blocks(*SHELL) for c in shell_commands(b)]


def _console_script() -> str:
    exe = Path(sys.executable).parent / "motionkit"
    if not exe.exists():
        pytest.skip("the motionkit console script is not installed next to this python")
    return str(exe)


def _docs_dir(path: Path) -> Path:
    (path / "problems").symlink_to(ROOT / "problems", target_is_directory=True)
    return path


@pytest.fixture
def docs_cwd(tmp_path: Path) -> Path:
    return _docs_dir(tmp_path)


@pytest.fixture(scope="module")
def block_dirs(tmp_path_factory) -> dict[str, Path]:
    """One directory per shell block: its commands run in order there (a later one may use what an
    earlier one wrote, as a reader typing them would)."""
    return {}


def test_the_docs_have_examples():
    """The parsers find what is there (a parser that found nothing would pass every case)."""
    assert len(_blocks("yaml", fragments=False)) >= 1
    assert len(_blocks("python")) >= 1
    assert len([c for c in _commands() if not c.skip]) >= 5
    readme = code_blocks(ROOT / "README.md")
    assert any(b.lang in SHELL for b in readme) and any(b.lang == "python" for b in readme)


def test_block_parser_reads_lines_fragments_and_chains(tmp_path):
    md = tmp_path / "x.md"
    md.write_text(
        "text\n\n<!-- fragment -->\n```yaml\na: 1\n```\n\n```bash\n"
        "python3 -m venv .venv && motionkit list robots  # the robots\n"
        "motionkit solve \\\n  f.yaml --out r.json\n```\n"
    )
    yaml_block, sh = code_blocks(md)
    assert (yaml_block.line, yaml_block.lang, yaml_block.fragment, yaml_block.text) == (5, "yaml", True, "a: 1\n")
    assert not sh.fragment
    cmds = shell_commands(sh)
    assert {c.block for c in cmds} == {"x.md:9"}
    assert [(c.where, c.words, c.skip) for c in cmds] == [
        ("x.md:9", ("python3", "-m", "venv", ".venv"), "install"),
        ("x.md:9", ("motionkit", "list", "robots"), ""),
        ("x.md:10", ("motionkit", "solve", "f.yaml", "--out", "r.json"), ""),
    ]
    assert _classify(["rm", "-rf", "x"]) == UNKNOWN


@pytest.mark.parametrize("block", _blocks("yaml", fragments=False), ids=lambda b: b.where)
def test_yaml_block_loads_as_a_problem(block, tmp_path):
    from motionkit.problems import load_problem_text

    loaded = load_problem_text(block.text, tmp_path, file=block.where)
    assert loaded.planners, block.where


@pytest.mark.parametrize("block", _blocks("yaml", fragments=True), ids=lambda b: b.where)
def test_yaml_fragment_parses(block):
    from motionkit.problems.loader import parse_yaml

    assert isinstance(parse_yaml(block.text, block.where), dict), block.where


@pytest.mark.parametrize("block", _blocks("json"), ids=lambda b: b.where)
def test_json_block_is_a_result_list(block):
    from motionkit.planners.result import Result

    data = json.loads(block.text)
    assert isinstance(data, list) and data, block.where
    for record in data:
        assert Result.from_dict(record).planner, block.where


@pytest.mark.parametrize("command", _commands(), ids=lambda c: f"{c.where} {' '.join(c.words[:3])}")
def test_shell_command_runs(command, block_dirs, tmp_path_factory):
    assert command.skip != UNKNOWN, (
        f"{command.where}: no rule for `{' '.join(command.words)}`: make it a motionkit command "
        "or add a reason to SKIPPED"
    )
    if command.skip:
        pytest.skip(f"{command.where}: {SKIPPED[command.skip]}")
    if command.block not in block_dirs:
        block_dirs[command.block] = _docs_dir(tmp_path_factory.mktemp("docs-block"))
    argv = [_console_script(), *command.words[1:]]
    proc = subprocess.run(argv, cwd=block_dirs[command.block], capture_output=True, text=True, timeout=TIMEOUT_S)
    assert proc.returncode == 0, (
        f"{command.where}: `{' '.join(command.words)}` exited {proc.returncode}\n"
        f"stdout: {proc.stdout[-2000:]}\nstderr: {proc.stderr[-2000:]}"
    )
    assert "Traceback" not in proc.stderr, command.where


@pytest.mark.parametrize("block", _blocks("python"), ids=lambda b: b.where)
def test_python_block_runs(block, docs_cwd):
    proc = subprocess.run(
        [sys.executable, "-c", block.text], cwd=docs_cwd, capture_output=True, text=True, timeout=TIMEOUT_S
    )
    assert proc.returncode == 0, f"{block.where}: the Python block failed\n{proc.stderr[-3000:]}"
