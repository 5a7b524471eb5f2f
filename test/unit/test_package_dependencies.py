"""package.xml declares every dependency the code uses, under the tag that makes it available
where it is used, and tools/debian-packages.txt is exactly what package.xml gives through
tools/debian_packages.py. Static: the sources are parsed, nothing is imported or run, except
setup.sh's own reading of the Debian list."""

from __future__ import annotations

import ast
import importlib.util
import pathlib
import re
import subprocess
import sys
import xml.etree.ElementTree as ET

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]

_spec = importlib.util.spec_from_file_location("debian_packages", REPO / "tools/debian_packages.py")
debian_packages = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(debian_packages)

BUILD = frozenset({"buildtool_depend", "depend", "build_depend"})
EXEC = frozenset({"depend", "exec_depend"})
ANY = BUILD | EXEC | {"test_depend"}

# Python module -> the rosdep key that provides it. A ROS package's module has the package's
# name, so a module not listed here must be a key of package.xml itself.
MODULE_KEYS = {
    "catkin_pkg": "python3-catkin-pkg",
    "setuptools": "python3-setuptools",
    "cv2": "python3-opencv",
    "numpy": "python3-numpy",
    "yaml": "python3-yaml",
    "sklearn": "python3-sklearn",
    "scipy": "python3-scipy",
    "matplotlib": "python3-matplotlib",
    "tqdm": "python3-tqdm",
    "mujoco": "python3-mujoco-pip",
    "rosbags": "python3-rosbags-pip",
    "rospkg": "python3-rospkg",
    "pytest": "python3-pytest",
    "hypothesis": "python3-hypothesis",
}
# rosdistro has no rosdep key for these (module -> PyPI name): tools/requirements-venv.txt
# carries them, and package.xml says so in a comment.
WITHOUT_ROSDEP_KEY = {"ray": "ray"}
# The package's own modules: its Python package, and helpers the tests and tools import from
# their own directories (each must exist as a file, see test_own_modules_are_files).
OWN_MODULES = {
    "online_behavior_selection",
    "controller_fakes",
    "sim_helpers",
    "record_fakes",
    "supervisor_ft_sequence",
    "vision_synthetic_views",
    "test_sim_ball_pickup",
}
# Where Python code lives, and which tags make a dependency available to it.
PYTHON_SOURCES = (
    ("src", EXEC),
    ("scripts", EXEC),
    ("setup.py", BUILD),
    ("test", ANY),
    ("benchmarks", ANY),
    ("tools", ANY),
)

# Executables the Python code starts (first word of a literal argv, or shutil.which's argument)
# -> the rosdep key that installs them.
COMMAND_KEYS = {
    "roslaunch": "roslaunch",
    "rosmaster": "rosmaster",
    "rosrun": "rosbash",
    "rosbag": "rosbag",
    "rosparam": "rosparam",
    "rviz": "rviz",
    "Xvfb": "xvfb",
    "import": "imagemagick",
}
# Executables the code uses without depending on them, and why.
COMMANDS_WITHOUT_DEPENDENCY = {
    "bash": "Debian essential",
    "true": "Debian essential",
    "setpriv": "util-linux, Debian essential",
    "git": "optional: a record's source revision is None outside a git checkout",
    "perf": "optional profiler of benchmarks/profile_episode.py, skipped when absent",
    "py-spy": "optional profiler of benchmarks/profile_episode.py, refused with a reason",
}

# C++: the first directory of an #include -> the rosdep key (a ROS package's headers are under
# its own name, so a directory not listed here must be a key itself).
INCLUDE_KEYS = {
    "ros": "roscpp",
    "boost": "boost",
    "Eigen": "eigen",
    "kdl": "liborocos-kdl-dev",
    "urdf_parser": "liburdfdom-dev",
    "opencv2": "libopencv-dev",
    "visp3": "visp",
    "gtest": "gtest",
}
# CMake find_package names -> rosdep keys.
CMAKE_KEYS = {
    "Eigen3": "eigen",
    "orocos_kdl": "liborocos-kdl-dev",
    "urdfdom": "liburdfdom-dev",
    "OpenCV": "libopencv-dev",
    "VISP": "visp",
}
# Used only when found (find_package QUIET; its #include is guarded): the Barrett driver's
# messages, which no ROS 1 release ships; the nodelet serialises the same message without them.
OPTIONAL_PACKAGES = {"wam_msgs"}
CXX_SOURCES = (("src", BUILD), ("include", BUILD), ("test", ANY), ("benchmarks", ANY))


@pytest.fixture(scope="module")
def deps():
    return debian_packages.read_dependencies(REPO / "package.xml")


def _missing(what: str, key: str, deps: dict, allowed: frozenset) -> str | None:
    """A reason if package.xml does not make `key` available under one of the `allowed` tags."""
    if set(deps.get(key, ())) & allowed:
        return None
    tags = ", ".join(f"<{t}>" for t in sorted(allowed))
    return f"{what}: package.xml has no {key} under {tags}"


# --- Python ---------------------------------------------------------------------------------
def _is_python(path: pathlib.Path) -> bool:
    if path.suffix == ".py":
        return True
    if path.suffix:
        return False
    with path.open("rb") as f:
        first = f.readline()
    return first.startswith(b"#!") and b"python" in first


def python_files(where: str):
    root = REPO / where
    if root.is_file():
        return [root]
    return sorted(p for p in root.rglob("*") if p.is_file() and _is_python(p))


def _literal(node) -> str | None:
    return node.value if isinstance(node, ast.Constant) and isinstance(node.value, str) else None


def imported_modules(source: str) -> list[tuple[int, str]]:
    """(line, top-level module) of every absolute import, also pytest.importorskip("x") and
    importlib.import_module("x") with a literal name."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name.split(".")[0]) for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            found.append((node.lineno, node.module.split(".")[0]))
        elif isinstance(node, ast.Call) and node.args:
            name = ast.unparse(node.func).rsplit(".", 1)[-1]
            literal = _literal(node.args[0])
            if name in ("importorskip", "import_module") and literal:
                found.append((node.lineno, literal.split(".")[0]))
    return found


def started_commands(source: str) -> list[tuple[int, str]]:
    """(line, executable) the code starts: a literal argv's first word passed to a call of
    subprocess (run, Popen, check_output, ...), and shutil.which's argument."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if not isinstance(node, ast.Call) or not node.args:
            continue
        func = ast.unparse(node.func)
        first = node.args[0]
        if func.endswith("which") and _literal(first):
            found.append((node.lineno, _literal(first)))
        elif func.startswith("subprocess.") and isinstance(first, ast.List | ast.Tuple):
            word = _literal(first.elts[0]) if first.elts else None
            if word:
                found.append((node.lineno, word))
    return found


def undeclared_imports(label: str, source: str, deps: dict, allowed: frozenset) -> list[str]:
    problems = []
    for line, module in imported_modules(source):
        if module in sys.stdlib_module_names or module in OWN_MODULES:
            continue
        if module in WITHOUT_ROSDEP_KEY:
            continue  # test_modules_without_rosdep_key_are_in_the_venv_requirements
        key = MODULE_KEYS.get(module, module)
        problem = _missing(f"{label}:{line} imports {module}", key, deps, allowed)
        if problem:
            problems.append(problem)
    return problems


def undeclared_commands(label: str, source: str, deps: dict, allowed: frozenset) -> list[str]:
    problems = []
    for line, command in started_commands(source):
        if command in COMMANDS_WITHOUT_DEPENDENCY or "/" in command:
            continue
        if command not in COMMAND_KEYS:
            problems.append(f"{label}:{line} starts {command!r}: no rosdep key for it in this test")
            continue
        problem = _missing(f"{label}:{line} starts {command}", COMMAND_KEYS[command], deps, allowed)
        if problem:
            problems.append(problem)
    return problems


@pytest.mark.parametrize(("where", "allowed"), PYTHON_SOURCES, ids=[w for w, _ in PYTHON_SOURCES])
def test_every_python_import_is_a_dependency(where, allowed, deps):
    files = python_files(where)
    assert files, f"no Python files under {where}"
    problems = []
    for path in files:
        label = str(path.relative_to(REPO))
        problems += undeclared_imports(label, path.read_text(), deps, allowed)
    assert not problems, "\n".join(problems)


@pytest.mark.parametrize(("where", "allowed"), PYTHON_SOURCES, ids=[w for w, _ in PYTHON_SOURCES])
def test_every_started_executable_is_a_dependency(where, allowed, deps):
    problems = []
    for path in python_files(where):
        label = str(path.relative_to(REPO))
        problems += undeclared_commands(label, path.read_text(), deps, allowed)
    assert not problems, "\n".join(problems)


def test_the_import_check_finds_what_is_missing(deps):
    source = (
        "import os\nimport requests\nfrom yaml import safe_load\nimport hypothesis.strategies\n"
    )
    problems = undeclared_imports("x.py", source, deps, EXEC)
    assert [p.split(":")[1] for p in problems] == ["2 imports requests", "4 imports hypothesis"]
    assert undeclared_imports("x.py", source.replace("requests", "json"), deps, ANY) == []
    lazy = "import pytest\nrospkg = pytest.importorskip('no_such_module.sub')\n"
    assert undeclared_imports("t.py", lazy, deps, EXEC) == [
        "t.py:1 imports pytest: package.xml has no python3-pytest under <depend>, <exec_depend>",
        "t.py:2 imports no_such_module: package.xml has no no_such_module under "
        "<depend>, <exec_depend>",
    ]


def test_the_command_check_finds_what_is_missing(deps):
    source = (
        "import subprocess, shutil\n"
        "subprocess.run(['Xvfb', ':1'])\n"
        "subprocess.Popen(['ffmpeg', '-i', 'x'])\n"
        "shutil.which('roslaunch')\n"
    )
    assert [p.split(":")[1] for p in undeclared_commands("x.py", source, deps, EXEC)] == [
        "2 starts Xvfb",  # a test dependency only
        "3 starts 'ffmpeg'",
    ]


def test_own_modules_are_files():
    """The allowlist names only modules of this repository, never a third-party one."""
    for module in OWN_MODULES:
        hits = list(REPO.glob(f"src/{module}/__init__.py")) + [
            p for where in ("test", "benchmarks") for p in (REPO / where).rglob(f"{module}.py")
        ]
        assert hits, f"{module} is in OWN_MODULES but no file of this repository defines it"


def test_modules_without_rosdep_key_are_in_the_venv_requirements():
    required = requirement_names()
    package_xml = (REPO / "package.xml").read_text()
    for module, pypi in WITHOUT_ROSDEP_KEY.items():
        assert pypi in required, f"{module}: {pypi} is not in tools/requirements-venv.txt"
        assert re.search(rf"<!--[^>]*\b{pypi}\b[^>]*-->", package_xml), (
            f"package.xml: no comment says where {pypi} comes from"
        )


# --- C++ and CMake --------------------------------------------------------------------------
INCLUDE = re.compile(r'^\s*#\s*include\s*[<"]([^>"/]+)/[^>"]*[>"]', re.M)


def test_every_cxx_include_is_a_dependency(deps):
    problems = []
    for where, allowed in CXX_SOURCES:
        files = [p for p in (REPO / where).rglob("*") if p.suffix in (".h", ".hpp", ".cpp", ".cc")]
        assert files or where == "benchmarks", f"no C++ files under {where}"
        for path in files:
            for m in INCLUDE.finditer(path.read_text()):
                root = m.group(1)
                if root == "online_behavior_selection" or root in OPTIONAL_PACKAGES:
                    continue
                line = path.read_text().count("\n", 0, m.start()) + 1
                what = f"{path.relative_to(REPO)}:{line} includes <{root}/...>"
                problem = _missing(what, INCLUDE_KEYS.get(root, root), deps, allowed)
                if problem:
                    problems.append(problem)
    assert not problems, "\n".join(problems)


def _cmake_calls(name: str) -> list[list[str]]:
    text = re.sub(r"#[^\n]*", "", (REPO / "CMakeLists.txt").read_text())
    return [m.group(1).split() for m in re.finditer(rf"\b{name}\s*\(([^)]*)\)", text)]


def test_every_cmake_package_is_a_dependency(deps):
    problems = []
    calls = _cmake_calls("find_package")
    assert calls, "CMakeLists.txt: no find_package"
    for args in calls:
        name = args[0]
        if name == "catkin":
            assert _missing("find_package(catkin)", "catkin", deps, BUILD) is None
            components = args[args.index("COMPONENTS") + 1 :] if "COMPONENTS" in args else []
            for component in components:
                what = f"CMakeLists.txt: catkin component {component}"
                problems.append(_missing(what, component, deps, BUILD))
        elif name in OPTIONAL_PACKAGES:
            assert "REQUIRED" not in args, f"CMakeLists.txt: {name} is optional, not REQUIRED"
        else:
            what = f"CMakeLists.txt: find_package({name})"
            problems.append(_missing(what, CMAKE_KEYS.get(name, name), deps, ANY))
    for args in _cmake_calls("catkin_package"):
        exported = args[args.index("CATKIN_DEPENDS") + 1 :] if "CATKIN_DEPENDS" in args else []
        for key in exported:
            if key.isupper():  # the next keyword (DEPENDS, LIBRARIES, ...)
                break
            problems.append(_missing(f"CMakeLists.txt: CATKIN_DEPENDS {key}", key, deps, EXEC))
    problems = [p for p in problems if p]
    assert not problems, "\n".join(problems)


# --- launch files ---------------------------------------------------------------------------
PKG_ATTRIBUTE = re.compile(r'\bpkg="([^"$]+)"|\$\(find ([^)\s]+)\)')


@pytest.mark.parametrize(
    ("pattern", "allowed"), (("launch/*.launch", EXEC), ("test/rostest/*.test", ANY))
)
def test_every_launched_package_is_a_dependency(pattern, allowed, deps):
    files = sorted(REPO.glob(pattern))
    assert files, f"no {pattern}"
    problems = []
    for path in files:
        text = path.read_text()
        for m in PKG_ATTRIBUTE.finditer(text):
            pkg = m.group(1) or m.group(2)
            if pkg == "online_behavior_selection":
                continue
            line = text.count("\n", 0, m.start()) + 1
            problem = _missing(f"{path.relative_to(REPO)}:{line} uses {pkg}", pkg, deps, allowed)
            if problem:
                problems.append(problem)
    assert not problems, "\n".join(problems)


# --- the Debian list ------------------------------------------------------------------------
def requirement_names() -> set[str]:
    names = set()
    for line in (REPO / "tools/requirements-venv.txt").read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if line:
            names.add(re.split(r"[=<>!~\[;\s]", line, maxsplit=1)[0].lower())
    return names


def test_the_debian_list_is_what_package_xml_gives(deps):
    written = (REPO / "tools/debian-packages.txt").read_text()
    assert written == debian_packages.render(deps), (
        "tools/debian-packages.txt differs from package.xml: "
        "run `python3 tools/debian_packages.py --write`"
    )


def test_every_dependency_has_a_debian_package_or_a_pypi_name(deps):
    for key in deps:
        assert (key in debian_packages.DEBIAN) != (key in debian_packages.PYPI), key
    required = requirement_names()
    for key in deps:
        if key in debian_packages.PYPI:
            pypi = debian_packages.PYPI[key]
            assert pypi in required, f"{key}: {pypi} is not in tools/requirements-venv.txt"


def test_setup_reads_every_name_of_the_list():
    """The exact pipeline tools/setup.sh reads the list with gives plain Debian package names,
    one for each line that is no comment."""
    setup = (REPO / "tools/setup.sh").read_text()
    m = re.search(r"mapfile -t wanted < <\((sed .*?debian-packages\.txt\")\)", setup, re.S)
    assert m, "tools/setup.sh: the line that reads tools/debian-packages.txt was not found"
    pipeline = m.group(1).replace('"$REPO', f'"{REPO}')
    out = subprocess.run(["bash", "-c", pipeline], capture_output=True, text=True, check=True)
    names = out.stdout.split("\n")[:-1]
    text = (REPO / "tools/debian-packages.txt").read_text()
    assert names == debian_packages.listed_packages(text)
    assert len(names) == len(set(names)), "a Debian package listed twice"
    bad = [n for n in names if not re.fullmatch(r"[a-z0-9][a-z0-9.+-]+", n)]
    assert not bad, f"not Debian package names: {bad}"


def _package_xml(tmp_path, extra: str) -> pathlib.Path:
    path = tmp_path / "package.xml"
    path.write_text(
        '<?xml version="1.0"?>\n<package format="3"><name>p</name>'
        "<buildtool_depend>catkin</buildtool_depend>" + extra + "</package>\n"
    )
    return path


def test_the_tool_refuses_an_unmapped_key_and_a_stale_list(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(debian_packages, "PACKAGE_XML", _package_xml(tmp_path, ""))
    monkeypatch.setattr(debian_packages, "DEBIAN_LIST", tmp_path / "debian-packages.txt")
    assert debian_packages.main(["--check"]) == 1  # no list yet
    assert "debian-packages.txt: cannot read" in capsys.readouterr().err
    assert debian_packages.main(["--write"]) == 0
    assert debian_packages.main(["--check"]) == 0
    assert debian_packages.listed_packages(debian_packages.DEBIAN_LIST.read_text())[0] == "catkin"

    monkeypatch.setattr(
        debian_packages,
        "PACKAGE_XML",
        _package_xml(tmp_path, "<test_depend>python3-scipy</test_depend>"),
    )
    assert debian_packages.main(["--check"]) == 1
    err = capsys.readouterr().err
    assert "differs from what package.xml gives" in err and err.count("\n") == 1

    monkeypatch.setattr(
        debian_packages,
        "PACKAGE_XML",
        _package_xml(tmp_path, "<exec_depend>python3-no-such-key</exec_depend>"),
    )
    assert debian_packages.main([]) == 1
    err = capsys.readouterr().err
    assert "'python3-no-such-key' has no Debian 12 package" in err and err.count("\n") == 1


def test_a_broken_package_xml_is_one_line(tmp_path, monkeypatch, capsys):
    broken = tmp_path / "package.xml"
    broken.write_text("<package><name>p</name>")
    monkeypatch.setattr(debian_packages, "PACKAGE_XML", broken)
    assert debian_packages.main([]) == 1
    err = capsys.readouterr().err
    assert str(broken) in err and err.count("\n") == 1


def test_package_xml_is_valid_for_catkin():
    package = pytest.importorskip("catkin_pkg.package")
    parsed = package.parse_package(REPO / "package.xml")
    parsed.validate()  # raises InvalidPackage with catkin's reason
    declared = {d.name for d in parsed.build_depends + parsed.exec_depends + parsed.test_depends}
    assert declared | {d.name for d in parsed.buildtool_depends} == set(
        debian_packages.read_dependencies(REPO / "package.xml")
    )


# --- licence --------------------------------------------------------------------------------
# SPDX identifier -> (the licence text's title line, a sentence only that licence has)
LICENCE_TEXTS = {
    "BSD-3-Clause": (
        "BSD 3-Clause License",
        "Neither the name of the copyright holder nor the names of its\n   contributors",
    ),
}


def test_license_file_is_the_licence_package_xml_names():
    root = ET.parse(REPO / "package.xml").getroot()
    licences = [e.text.strip() for e in root.findall("license")]
    assert len(licences) == 1, f"package.xml: one <license> expected, found {licences}"
    assert licences[0] in LICENCE_TEXTS, f"package.xml: no text known for {licences[0]}"
    title, clause = LICENCE_TEXTS[licences[0]]
    text = (REPO / "LICENSE").read_text()
    assert text.splitlines()[0] == title
    assert clause in text
    holders = [e.text.strip() for e in root.findall("author") + root.findall("maintainer")]
    copyright_lines = [line for line in text.splitlines() if line.startswith("Copyright (c)")]
    assert copyright_lines and any(holders[0] in line for line in copyright_lines), (
        f"LICENSE: no copyright line for {holders[0]}"
    )
