"""One version everywhere, and what a release carries: the Cargo workspace's
version is the package's, the CLI's and the changelog's newest release; the
license files are at the root and in every published crate."""

import ast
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


def literal_numbers(source):
    """(line, number, context) of every number written into a string literal
    of ``source`` that is not a reference (Table, §, Fig., an equation), a
    trajectory's name, an enumeration or code (a `span`), nor a docstring or
    a format spec: what prose would state without computing it."""
    tree = ast.parse(source)
    skip = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.FormattedValue) and node.format_spec is not None:
            skip |= {id(c) for c in ast.walk(node.format_spec)}
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef, ast.Module)) and node.body:
            first = node.body[0]
            if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant):
                skip.add(id(first.value))
        if isinstance(node, ast.Subscript):  # x["3.8"], the tables' keys
            skip |= {id(c) for c in ast.walk(node.slice)}
    reference = re.compile(
        r"`[^`]*`"                                        # code
        r"|(?:Tables?|Figs?\.|[Cc]hapters?|[Tt]rajector(?:y|ies)|legs?|steps?|laps?|remarks?)[\s-]+(?=\d)"
        r"\d+(?:\.\d+)?(?:(?:\s*[–,/]\s*|,? and |\s+or\s+)\d+(?:\.\d+)?)*"
        r"|§\d+(?:\.\d+)?(?:,\s*§\d+(?:\.\d+)?)*"
        r"|\(\d+\.\d+\)(?:[–-]\(\d+\.\d+\))?"               # (3.13), (3.21)–(3.22)
        r"|\(\d\)"                                        # (1) … enumerations
        r"|\b\d-(?:RPS|D|DOF)\b"                          # 3-RPS, 6-D
        r"|^\s*\d+(?:\.\d+)?(?:-ideal)?\s*$"              # a table's key
        r"|\d+\.\d+/\w+"                                  # a run's key: 4.6/pid
        r"|π/\d"
    )
    gcode = re.compile(r"(?:\s*(?:%|\([^)]*\)|[A-Z]-?\d+(?:\.\d+)?))+\s*")
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in skip:
            if all(gcode.fullmatch(line) for line in node.value.splitlines() or [""]) or "[0-9" in node.value:
                continue  # a G-code block or a pattern, not prose
            text = reference.sub(" ", node.value)
            for m in re.finditer(r"(?<![\w.])\d+(?:\.\d+)?(?:e[−-]?\d+)?", text):
                out.append((node.lineno, m.group(), " ".join(text[max(0, m.start() - 40):m.end() + 20].split())))
    return out


#: The modules that write the report's prose and the labels it prints.
REPORT_SOURCES = ("report.py", "rig.py")


def test_the_reports_prose_states_only_numbers_its_run_computes_or_uses():
    # Every number in the report's text is formatted from a value of the run
    # (a result, a setting the run uses, a printed thesis value): none is
    # written into a string, where it would outlive a change to the code.
    found = {name: literal_numbers((ROOT / "python" / "rps3" / name).read_text(encoding="utf-8"))
             for name in REPORT_SOURCES}
    assert found == {name: [] for name in REPORT_SOURCES}, found
    # The check finds what it looks for, and lets references and formatted values pass.
    probe = ('''md.append("CCS rings on legs 2 and 3 (Table 4.4, (3.13), §4.4); the run leaves the stroke at 2.4 s, "'''
             '''f"~{x:.3g}× the rig's ({t:g} s) on trajectory 2, `G64 P0.01`")''')
    assert [n for _, n, _ in literal_numbers(probe)] == ["2.4"]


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


def _elf_machine_and_glibc(data: bytes) -> tuple[int, set[str]]:
    """An ELF64 little-endian shared object's `e_machine` and the GLIBC_x.y
    version names it needs (its `.gnu.version_r` entries, through the
    section headers and the string table they link to)."""
    import struct

    assert data[:4] == b"\x7fELF" and data[4] == 2 and data[5] == 1, "ELF64, little-endian"
    machine = struct.unpack_from("<H", data, 18)[0]
    shoff, = struct.unpack_from("<Q", data, 40)
    shentsize, shnum = struct.unpack_from("<HH", data, 58)
    sections = [struct.unpack_from("<IIQQQQIIQQ", data, shoff + i * shentsize) for i in range(shnum)]
    needs = set()
    for _name, kind, _flags, _addr, offset, _size, link, info, _align, _entsize in sections:
        if kind != 0x6FFFFFFE:  # SHT_GNU_verneed
            continue
        strtab = sections[link][4]
        at = offset
        for _ in range(info):
            _version, count, _file, aux, nxt = struct.unpack_from("<HHIII", data, at)
            a = at + aux
            for _ in range(count):
                _hash, _flags2, _other, name, anext = struct.unpack_from("<IHHII", data, a)
                end = data.index(b"\0", strtab + name)
                needs.add(data[strtab + name:end].decode())
                a += anext
            at += nxt
    return machine, {n for n in needs if n.startswith("GLIBC_")}


def test_the_arm_wheel_is_aarch64_code_needing_at_most_glibc_2_17():
    # make wheel-aarch64 cross-compiles it and runs this test (make test
    # deselects it); the README names it and its size. Its extension is
    # read, not run.
    import zipfile

    wheels = sorted((ROOT / "target" / "wheels-aarch64").glob("rps3-*.whl"))
    if not wheels:
        pytest.skip("no Arm wheel built (make wheel-aarch64)")
    wheel = wheels[-1]
    assert "-abi3-" in wheel.name and "manylinux2014_aarch64" in wheel.name
    with zipfile.ZipFile(wheel) as z:
        (so,) = [n for n in z.namelist() if n.endswith(".so")]
        machine, glibc = _elf_machine_and_glibc(z.read(so))
    assert machine == 183, f"e_machine {machine} (183 is AArch64)"
    newest = max(tuple(int(x) for x in g.removeprefix("GLIBC_").split(".")) for g in glibc)
    assert newest <= (2, 17), sorted(glibc)
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    found = re.search(r"The Arm wheel:\s+`(rps3-[^`]+\.whl)`, ([0-9.]+) MB\.", text)
    assert found, "the README's Arm wheel sentence"
    assert found.group(1) == wheel.name
    assert float(found.group(2)) == round(wheel.stat().st_size / 1e6, 1)


def test_the_elf_reader_finds_the_host_extensions_architecture_and_glibc_needs():
    # The same reader on the installed x86-64 extension: EM_X86_64 (62), and
    # it does list GLIBC versions (so an empty set above would be a misread).
    so = Path(rps3._rps3.__file__)
    machine, glibc = _elf_machine_and_glibc(so.read_bytes())
    assert machine == 62
    assert glibc and all(g.startswith("GLIBC_2.") for g in glibc)


def _public_modules(crate: str):
    """(path, file) of every `pub mod` of a crate, recursively from lib.rs."""
    src = ROOT / "crates" / crate / "src"
    out = []

    def walk(file: Path, prefix: str, directory: Path):
        for m in re.finditer(r"^\s*pub mod (\w+);", file.read_text(encoding="utf-8"), re.M):
            name = m.group(1)
            child = directory / f"{name}.rs"
            if not child.exists():
                child = directory / name / "mod.rs"
            out.append((prefix + name, child))
            walk(child, f"{prefix}{name}::", child.parent if child.name == "mod.rs" else child.parent / name)

    walk(src / "lib.rs", f"{crate}::", src)
    return out


def _runs_an_example(file: Path) -> bool:
    """Whether the module docs (`//!`) open a code block rustdoc compiles and
    runs (untagged or `rust`, not `ignore`, `no_run`, `text`, `compile_fail`)."""
    inside = False
    for line in file.read_text(encoding="utf-8").splitlines():
        if not line.startswith("//!"):
            continue
        text = line[3:].strip()
        if not text.startswith("```"):
            continue
        if not inside:  # an opening fence: its tags say what rustdoc does
            tags = {t.strip() for t in text[3:].split(",") if t.strip()}
            if tags <= {"rust"}:
                return True
        inside = not inside
    return False


def test_every_public_module_of_the_published_crates_has_an_example_that_runs(tmp_path):
    # `cargo test` runs each as a doctest (make test-rust).
    modules = [m for crate in PUBLISHED for m in _public_modules(crate)]
    assert len(modules) > 60, "the module walk found the crates' modules"
    missing = [name for name, file in modules if not _runs_an_example(file)]
    assert missing == [], missing
    # The check tells an example that runs from one that does not.
    for block, runs in (("```", True), ("```rust", True), ("```ignore", False), ("```rust,no_run", False),
                        ("```text", False)):
        f = tmp_path / "m.rs"
        f.write_text(f"//! Docs.\n//!\n//! {block}\n//! let x = 1;\n//! ```\n/// ```\nfn f() {{}}\n")
        assert _runs_an_example(f) is runs, block


def _public_callables():
    """(name, object) of every function and public method the package's
    top-level API (``rps3.__all__``) exposes; exceptions excluded."""
    import inspect

    out = []
    for name in rps3.__all__:
        obj = getattr(rps3, name)
        if inspect.isclass(obj):
            if issubclass(obj, BaseException):
                continue
            for attr, value in vars(obj).items():
                if not attr.startswith("_") and (callable(value) or isinstance(value, (staticmethod, classmethod))):
                    out.append((f"{name}.{attr}", getattr(obj, attr)))
        elif callable(obj):
            out.append((name, obj))
    return out


#: Modules whose every public function and public class's method (``__all__``,
#: or what does not start with an underscore) is held to the same rule as the
#: top-level API: every public module of the package.
DOCUMENTED_MODULES = ("cli", "machine", "simulation", "trajectory", "sweep", "plots", "margins", "planning", "tune",
                      "robustness", "report", "calibration", "rig", "linuxcnc")


def test_every_public_function_of_the_top_level_api_says_what_it_raises():
    # Each docstring names its exceptions (or says it never raises): a caller
    # learns them from help() and the API reference, not from the source.
    import importlib
    import inspect

    callables = _public_callables()
    assert len(callables) > 30
    for name in DOCUMENTED_MODULES:
        mod = importlib.import_module(f"rps3.{name}")
        public = getattr(mod, "__all__", None) or [n for n in vars(mod) if not n.startswith("_")]
        own = [(n, getattr(mod, n)) for n in public if getattr(getattr(mod, n), "__module__", None) == mod.__name__]
        callables += [(f"{name}.{n}", f) for n, f in own if inspect.isfunction(f)]
        callables += [(f"{name}.{n}.{m}", f) for n, c in own if inspect.isclass(c) and not issubclass(c, BaseException)
                      for m, f in vars(c).items() if not m.startswith("_") and inspect.isfunction(f)]
    silent = [name for name, f in callables
              if not re.search(r"[Rr]aises?\b|Never raises|Error\b", inspect.getdoc(f) or "")]
    assert silent == [], silent
