"""One version everywhere, and what a release carries: the Cargo workspace's
version is the package's, the CLI's and the changelog's newest release; the
license files are at the root and in every published crate."""

import importlib.metadata
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

import rps3
from rps3.cli import main

ROOT = Path(__file__).resolve().parents[2]
PUBLISHED = ("rps3-core", "rps3-sim", "rps3-ffi")


def workspace_version() -> str:
    with open(ROOT / "Cargo.toml", "rb") as f:
        return tomllib.load(f)["workspace"]["package"]["version"]


def test_the_package_the_wheel_and_the_cli_carry_the_workspace_version(capsys):
    version = workspace_version()
    assert rps3.__version__ == version
    assert importlib.metadata.version("rps3") == version
    try:
        main(["--version"])
    except SystemExit as exit:
        assert exit.code == 0
    assert capsys.readouterr().out.strip() == f"rps3 {version}"
    out = subprocess.run([sys.executable, "-m", "rps3", "--version"], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == f"rps3 {version}"


def test_every_crate_takes_the_workspace_version_and_its_path_dependencies_name_one():
    for crate in PUBLISHED + ("rps3-py",):
        with open(ROOT / "crates" / crate / "Cargo.toml", "rb") as f:
            manifest = tomllib.load(f)
        assert manifest["package"]["version"] == {"workspace": True}, crate
        for name, dep in manifest.get("dependencies", {}).items():
            if isinstance(dep, dict) and "path" in dep and crate in PUBLISHED:
                assert dep.get("version") == workspace_version(), (crate, name)


def test_the_changelog_names_this_version_and_the_licenses_ship_with_each_crate():
    changelog = (ROOT / "CHANGELOG.md").read_text(encoding="utf-8")
    assert f"## [{workspace_version()}] - " in changelog
    assert "## [Unreleased]" in changelog
    mit = (ROOT / "LICENSE-MIT").read_text(encoding="utf-8")
    apache = (ROOT / "LICENSE-APACHE").read_text(encoding="utf-8")
    assert "Permission is hereby granted, free of charge" in mit
    assert "Apache License" in apache and "Version 2.0" in apache
    for crate in PUBLISHED:
        d = ROOT / "crates" / crate
        assert (d / "LICENSE-MIT").read_text(encoding="utf-8") == mit, crate
        assert (d / "LICENSE-APACHE").read_text(encoding="utf-8") == apache, crate
        assert (d / "README.md").stat().st_size > 0, crate


#: How a project is developed is no part of what it ships: words of that kind.
DEVELOPMENT_WORDS = re.compile(
    r"\b(sessions?|closing notes?|issues? #?\d+|earlier (?:session|stage|commit)s?|commits? before|TODO|FIXME|WIP)\b",
    re.IGNORECASE)


def development_words(text: str):
    return [m.group(0) for m in DEVELOPMENT_WORDS.finditer(text)]


def shipped_files():
    yield from (ROOT / "python" / "rps3").rglob("*.py")
    yield from (ROOT / "python" / "rps3").rglob("*.pyi")
    for crate in PUBLISHED:
        yield from (ROOT / "crates" / crate / "src").rglob("*.rs")
        yield from (ROOT / "crates" / crate).glob("*.md")
        yield from (ROOT / "crates" / crate / "examples").rglob("*.rs")
    yield from (ROOT / "crates" / "rps3-ffi" / "include").rglob("*.h")
    yield from (ROOT / "crates" / "rps3-ffi" / "linuxcnc").glob("*.[ch]")
    yield from (ROOT / "machines").glob("*.toml")
    for name in ("README.md", "CHANGELOG.md", "benches/REPORT.md"):
        yield ROOT / name


def test_nothing_shipped_speaks_of_how_it_was_developed():
    found = {}
    for path in shipped_files():
        words = development_words(path.read_text(encoding="utf-8"))
        if words:
            found[str(path.relative_to(ROOT))] = words
    assert not found, found
    # The check finds what it looks for.
    assert development_words("as tried in an earlier session (issue 15)") == ["earlier session", "issue 15"]


def test_the_readme_names_the_built_wheel_and_its_size():
    # make test builds the wheel first (target/wheels); the README states its
    # file name and size in MB to one decimal.
    wheels = sorted((ROOT / "target" / "wheels").glob("rps3-*.whl"))
    if not wheels:
        pytest.skip("no wheel built (make wheel)")
    wheel = wheels[-1]
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    found = re.search(r"The wheel:\s+`(rps3-[^`]+\.whl)`, ([0-9.]+) MB\.", text)
    assert found, "the README's wheel sentence"
    assert found.group(1) == wheel.name
    assert float(found.group(2)) == round(wheel.stat().st_size / 1e6, 1)
    assert "-abi3-" in wheel.name and "manylinux2014_x86_64" in wheel.name
    assert wheel.stat().st_size <= 3e6
