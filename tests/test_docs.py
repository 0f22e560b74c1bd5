"""The front door: the README is short, its links and pictures exist, its headline table is the committed
evaluation's; the docs site's pages are all in its navigation, its generated pages are current, every public
module has an API page and every public name a docstring.  (CI builds the site with ``mkdocs build --strict``,
which fails on a broken link; ``.ci/run``.)"""

import importlib
import inspect
import json
import pkgutil
import re
from pathlib import Path

import pytest
import yaml

import baselines
import snake_gym
from snake_gym import cards
from snake_gym.report import success_table

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
README = (ROOT / "README.md").read_text(encoding="utf-8")
#: The README's length, at most: "a README a reader finishes" (issue 26: about 250 lines).
README_MAX_LINES = 250
#: The rendered pictures, in all at most (issue 26: under 2 MB).
PICTURES_MAX_BYTES = 2_000_000


def relative_links(text: str) -> list[str]:
    """The targets of a Markdown text's links and images that are paths, not URLs or anchors."""
    targets = re.findall(r"\]\(([^)\s]+)\)", text)
    return [t.split("#")[0] for t in targets if not re.match(r"[a-z]+:", t) and not t.startswith("#")]


def test_the_readme_is_short_and_every_link_and_picture_in_it_exists():
    assert len(README.splitlines()) <= README_MAX_LINES
    links = relative_links(README)
    assert "docs/figures/robot.png" in links and "docs/evaluation/headline/bars.png" in links
    missing = [t for t in links if not (ROOT / t).exists()]
    assert not missing


def test_the_quickstart_is_two_commands_the_second_the_one_ci_runs():
    quickstart = README.split("## Quickstart")[1].split("\n## ")[0]
    commands = re.findall(r"```bash\n(.*?)\n```", quickstart, re.S)
    assert len(commands) == 2
    assert commands[0].endswith(".venv/bin/python scripts/evaluate.py")
    test_command = commands[1].rsplit("&& ", 1)[1]
    assert test_command == ".venv/bin/python -m pytest"
    assert test_command in (ROOT / ".ci" / "run").read_text()


def test_the_readme_headline_is_the_committed_headline_evaluation():
    """The table between the README's headline markers is what the committed run's summary gives."""
    record = json.loads((DOCS / "evaluation" / "headline" / "summary.json").read_text())
    assert record["command"] == "python scripts/evaluate.py"  # the main job's default, as the README says
    table = README.split("<!-- headline:")[1].split("-->", 1)[1].split("<!-- /headline -->")[0].strip()
    assert table == success_table(record["summary"], list(record["policies"]), list(record["tasks"])).strip()
    assert f"over {record['episodes_per_cell']} episodes a cell" in README
    first, last = record["seeds"][0], record["seeds"][-1]
    assert f"evaluation seeds {first}-{last}" in README


def test_the_readme_verdicts_are_the_committed_headline_s_paired_comparison():
    """The verdicts between each pair of the README's markers are the committed headline's paired rows, as
    :func:`snake_gym.comparison.paired.paired_table` writes them."""
    from snake_gym.comparison.paired import paired_table

    record = json.loads((DOCS / "evaluation" / "headline" / "summary.json").read_text())
    markers = README.split("<!-- verdicts:")[1:]
    assert markers
    for marker in markers:
        pair = marker.split('"')[1]
        table = marker.split("-->", 1)[1].split("<!-- /verdicts -->")[0].strip()
        assert pair in record["paired"] and table == paired_table(record["paired"][pair]).strip(), pair


def test_the_pictures_are_small_and_the_readme_picture_is_the_render_scripts():
    pictures = [DOCS / "figures" / "robot.png", DOCS / "figures" / "pipe_climb.png"]
    assert sum(p.stat().st_size for p in pictures) < PICTURES_MAX_BYTES
    from snake_gym.pictures import ROBOT_ROWS

    assert len(ROBOT_ROWS) == 3
    assert {task for task, *_ in ROBOT_ROWS} == {"SnakeGym/PoleClimb-v2", "SnakeGym/PoleTransition-v2",
                                                        "SnakeGym/PoleHeld-v2"}


def tracked(folder: str) -> list[str]:
    """The files git tracks under ``folder`` (what a clone has; an evaluation's own output is not a page), or
    every file there where this is not a git checkout."""
    import subprocess

    try:
        out = subprocess.run(["git", "ls-files", folder], cwd=ROOT, capture_output=True, text=True, check=True)
        return out.stdout.split()
    except (OSError, subprocess.CalledProcessError):
        return [str(p.relative_to(ROOT)) for p in (ROOT / folder).rglob("*") if p.is_file()]


def nav_files(nav) -> list[str]:
    out = []
    for entry in nav:
        value = next(iter(entry.values())) if isinstance(entry, dict) else entry
        out += nav_files(value) if isinstance(value, list) else [value]
    return out


def test_every_page_is_in_the_navigation_and_every_navigation_entry_exists():
    config = yaml.safe_load((ROOT / "mkdocs.yml").read_text())
    listed = nav_files(config["nav"])
    assert len(listed) == len(set(listed))
    assert [f for f in listed if not (DOCS / f).is_file()] == []
    pages = {name.removeprefix("docs/") for name in tracked("docs") if name.endswith(".md")}
    assert "index.md" in pages and "tasks/PoleClimb.md" in pages
    assert sorted(pages - set(listed)) == []
    # every page the README links to is a page of the site
    linked = {t.removeprefix("docs/") for t in relative_links(README) if t.endswith(".md")}
    assert linked and linked <= set(listed)


def test_the_generated_pages_are_what_the_code_and_the_readme_give():
    """The task cards, their navigation and the home page, as ``scripts/docs_pages.py`` writes them (run it after
    a change)."""
    pages = cards.pages(README, baselines.tuned_fixed_offsets())
    assert set(pages) == {f"tasks/{snake_gym.task_name(i)}.md" for i in snake_gym.ENV_IDS} | {"index.md"}
    stale = [name for name, text in pages.items() if (DOCS / name).read_text(encoding="utf-8") != text]
    assert stale == []
    mkdocs = (ROOT / "mkdocs.yml").read_text(encoding="utf-8")
    assert cards.with_task_nav(mkdocs) == mkdocs
    # a card says what its task is: the held task's hand limit and drawn start, a pipe's inner diameter
    assert "140 N" in pages["tasks/PoleHeld.md"] and "U(3, 5) s" in pages["tasks/PoleHeld.md"]
    assert "26.0 cm inner" in pages["tasks/PipeClimb.md"] and "Version History" in pages["tasks/PipeClimb.md"]


def public_modules() -> list[str]:
    names = []
    for package in (snake_gym, baselines):
        names.append(package.__name__)
        names += [m.name for m in pkgutil.walk_packages(package.__path__, package.__name__ + ".")]
    return [n for n in names if not any(part.startswith("_") for part in n.split("."))]


def test_every_public_module_has_an_api_page():
    documented = set()
    for page in (DOCS / "api").glob("*.md"):
        documented |= set(re.findall(r"^::: ([\w.]+)$", page.read_text(), re.M))
    assert sorted(set(public_modules()) - documented) == []
    assert sorted(documented - set(public_modules())) == []


def undocumented(module) -> list[str]:
    """The public functions, classes, methods and properties of ``module`` without a docstring (a method's
    inherited one counts; the names of ``__all__``, or else those defined in the module)."""
    names = getattr(module, "__all__", None)
    if names is None:
        names = [n for n, o in vars(module).items() if not n.startswith("_")
                 and (inspect.isclass(o) or inspect.isfunction(o)) and o.__module__ == module.__name__]
    out = [] if inspect.getdoc(module) else [module.__name__]
    for name in names:
        obj = getattr(module, name)
        if not (inspect.isclass(obj) or inspect.isfunction(obj)):
            continue
        if not obj.__doc__:
            out.append(f"{module.__name__}.{name}")
        if inspect.isclass(obj):
            for attr, member in vars(obj).items():
                if attr.startswith("_"):
                    continue
                if isinstance(member, property):
                    if not member.fget.__doc__:
                        out.append(f"{module.__name__}.{name}.{attr}")
                elif inspect.isfunction(getattr(member, "__func__", member)):
                    if not inspect.getdoc(getattr(obj, attr)):
                        out.append(f"{module.__name__}.{name}.{attr}")
    return out


@pytest.mark.parametrize("name", public_modules())
def test_every_public_name_has_a_docstring(name):
    assert undocumented(importlib.import_module(name)) == []


def test_the_docstring_check_finds_a_missing_docstring():
    import types

    module = types.ModuleType("fake", "A module.")

    def documented():
        """Yes."""

    def bare():
        pass

    class Thing:
        """A thing."""

        def method(self):
            pass

        @property
        def size(self):
            return 1

    module.__all__ = ["documented", "bare", "Thing"]
    for obj in (documented, bare, Thing):
        obj.__module__ = "fake"
        setattr(module, obj.__name__, obj)
    assert undocumented(module) == ["fake.bare", "fake.Thing.method", "fake.Thing.size"]


def test_the_render_script_draws_the_readme_picture_from_seeded_episodes(tmp_path):
    """``render.py --robot`` at a small size: a frame per time of each row, the robot's orange in each
    (headless: ``tests/conftest.py`` sets ``MUJOCO_GL=egl`` unless it is set)."""
    import subprocess
    import sys

    from baselines import resolve_baseline
    from snake_gym.pictures import ROBOT_ROWS, frames

    task, policy, seed, times, _ = ROBOT_ROWS[2]
    shots = frames(task, resolve_baseline(policy, task), seed, times, 64)
    assert [round(t, 2) for t, _ in shots] == list(times)
    for _, frame in shots:
        assert frame.shape == (64, 64, 3)
        assert int(((frame[..., 0] > 150) & (frame[..., 1] < 140) & (frame[..., 2] < 100)).sum()) > 5
    assert not (shots[0][1] == shots[-1][1]).all()  # the robot moved
    with pytest.raises(ValueError, match="past the episode"):
        frames(task, resolve_baseline(policy, task), seed, (0.0, 1e3), 16)
    done = subprocess.run([sys.executable, str(ROOT / "scripts" / "render.py"), "--robot", "--size", "48", "--out",
                           str(tmp_path / "robot.png")], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "robot.png").stat().st_size > 10_000
