"""Every node's ROS API page (doc/nodes/<node>.md) lists exactly what its code uses: the topics
it subscribes to and publishes, the services it offers and calls, the parameters it reads and
those it sets; and where the code gives them, the parameters' defaults and the message and
service types are the page's. Static: the Python sources are parsed (ast), the C++ sources are
matched with patterns of the roscpp calls the nodelet uses; nothing is imported or run.

A page entry is a list item `- `name` (type) — meaning` under its section; parameters carry
their default in the parentheses. Names are written as the code writes them (relative, private
`~x` or global); the page says where a launch file remaps them.
"""

from __future__ import annotations

import ast
import pathlib
import re
from dataclasses import dataclass, field

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
PY = REPO / "src" / "online_behavior_selection"
PAGES = REPO / "doc" / "nodes"

SECTIONS = {
    "Subscribed topics": "subscribed",
    "Published topics": "published",
    "Services": "services",
    "Services called": "services_called",
    "Parameters": "parameters",
    "Parameters set": "parameters_set",
}
KINDS = tuple(SECTIONS.values())


@dataclass
class Node:
    page: str
    # (file under src/online_behavior_selection, top-level functions to read or None = all)
    python: list = field(default_factory=list)
    cpp: list = field(default_factory=list)  # files under the repository root
    # Functions through which the node reads a parameter named by their first (literal)
    # argument, and the prefix that argument gets: {function: prefix}.
    param_helpers: dict = field(default_factory=dict)
    # Where the keys of a node that reads its whole private namespace (`get_param("~")`, or
    # a getter over a dict of defaults) are declared: (file, dict or dataclass name).
    private_keys: list = field(default_factory=list)
    # Names the code builds at run time, not a literal: {(kind, expression as written): name
    # on the page, or None when the expression is a helper's own argument (its callers'
    # literals are the names)}.
    runtime: dict = field(default_factory=dict)


NODES = {
    "supervisor": Node(
        "supervisor.md",
        python=[("supervisor/node.py", None), ("supervisor/params.py", None)],
        # read_parameters' validating getters, over rospy.get_param("~" + key)
        param_helpers={"text": "~", "number": "~", "vector3": "~", "flag": "~", "get": "~"},
        runtime={
            # the input topics are parameters; the page names their defaults
            ("subscribed", "p.pose_topic"): "/wam/pose",
            ("subscribed", "p.wrench_topic"): "/fts/fts_states",
            ("subscribed", "p.image_topic"): "/camera/color/image_raw",
            ("parameters", "'~' + key"): None,  # the getter handed to read_parameters
            ("parameters", "name"): None,  # inside read_parameters' getters
        },
    ),
    "wam_sim": Node(
        "wam_sim.md",
        # the node and its parts by role (the model builder and the world use no ROS)
        python=[
            ("simulation/node.py", None),
            ("simulation/driver_interface.py", None),
            ("simulation/lockstep_server.py", None),
            ("simulation/camera_pipeline.py", None),
            ("simulation/ground_truth_publisher.py", None),
        ],
        param_helpers={"_number_param": "", "_names_param": ""},
        runtime={("parameters", "name"): None},  # inside _number_param and _names_param
    ),
    "fault_injector": Node(
        "fault_injector.md",
        python=[("simulation/fault_injector.py", None)],
        # an unload_nodelet fault: the manager it names
        runtime={("services_called", "f'{manager}/unload_nodelet'"): "<manager>/unload_nodelet"},
    ),
    "safety_monitor": Node(
        "safety_monitor.md",
        python=[("safety/node.py", None)],
        runtime={("parameters", "desc_param"): "robot_description"},  # ~robot_description_param
    ),
    "ball_detector": Node(
        "ball_detector.md",
        python=[("vision/detector_node.py", None)],
        private_keys=[
            ("vision/detector_node.py", "NODE_KEYS"),
            ("vision/ball_detector.py", "BallDetectorParams"),
        ],
    ),
    "belief_markers": Node("belief_markers.md", python=[("inspection/node.py", None)]),
    "world_markers": Node("world_markers.md", python=[("inspection/world_markers_node.py", None)]),
    "camera_overlay": Node("camera_overlay.md", python=[("inspection/overlay_node.py", None)]),
    "image_compressor": Node(
        "image_compressor.md",
        python=[
            (
                "inspection/image_codec_node.py",
                ("compressor_main", "parse_compressor_params", "_private_params"),
            )
        ],
        private_keys=[("inspection/image_codec_node.py", "COMPRESSOR_DEFAULTS")],
        runtime={("parameters", "'~' + k"): None},  # _private_params over COMPRESSOR_DEFAULTS
    ),
    "image_decompressor": Node(
        "image_decompressor.md",
        python=[("inspection/image_codec_node.py", ("decompressor_main",))],
    ),
    "belief_top": Node("belief_top.md", python=[("inspection/belief_top.py", None)]),
    "record_views": Node(
        "record_views.md",
        # record.py holds the command-line options (the topics' defaults), record_live.py the
        # node of the live modes, bag_io.py the default image topic
        python=[
            ("vision/record.py", None),
            ("vision/record_live.py", None),
            ("vision/bag_io.py", None),
        ],
        runtime={
            # the topics are command-line options; the page names their defaults
            ("subscribed", "args.image_topic"): "/camera/color/image_raw",
            ("subscribed", "args.depth_topic"): "/camera/aligned_depth_to_color/image_raw",
            ("subscribed", "args.info_topic"): "/camera/color/camera_info",
            ("subscribed", "args.label_topic"): "<--label-topic>",  # no default: optional
        },
    ),
    "controller": Node(
        "controller.md",
        cpp=[
            "src/controllers/ros/controller_nodelet.cpp",
            "src/controllers/ros/controller_node.cpp",
        ],
        runtime={
            ("parameters", "key"): None,  # inside ParamReader, whose callers name the keys
            ("parameters", "config_.robot_description"): "robot_description",
        },
    ),
}

# scripts/ executables that are not nodes with a ROS API of their own, and why.
NOT_NODES = {
    "check_task": "checks a task file offline",
    "evaluate": "runs the grid of episodes (each as run_episode does) and summarises them",
    "train_vision": "trains the vision classifier from bags, offline",
    "bag_analysis": "reads an episode bag offline (rosbags), prints figures",
    # starts the graph (roslaunch) and watches it from an in-process monitor whose only output
    # is the episode record; its topics are those the pages of the watched nodes list
    "run_episode": "starts and watches one episode, writes its record",
}

ROSPY_TOPIC_CALLS = {"Subscriber": "subscribed", "Publisher": "published"}
ROSPY_SERVICE_CALLS = {"Service": "services", "ServiceProxy": "services_called"}
# Helper objects that use a topic of their own.
IMPLIED_TOPICS = {
    "Updater": [("published", "/diagnostics")],  # diagnostic_updater
    "TransformBroadcaster": [("published", "/tf")],
    "StaticTransformBroadcaster": [("published", "/tf_static")],
    "TransformListener": [("subscribed", "/tf"), ("subscribed", "/tf_static")],
}


# --- what the code uses ------------------------------------------------------------------------
def _call_name(call: ast.Call) -> str:
    f = call.func
    return f.attr if isinstance(f, ast.Attribute) else f.id if isinstance(f, ast.Name) else ""


def _string_constants(tree) -> dict:
    """name -> the string literals assigned to it anywhere in the file (to resolve `gt + "x"`)."""
    out: dict = {}
    for n in ast.walk(tree):
        if isinstance(n, ast.Assign) and isinstance(n.value, ast.Constant):
            for t in n.targets:
                if isinstance(t, ast.Name) and isinstance(n.value.value, str):
                    out.setdefault(t.id, set()).add(n.value.value)
    return out


def _literal(expr, constants):
    """The string an expression always has (literal, a once-assigned name, their sum), else None."""
    if isinstance(expr, ast.Constant) and isinstance(expr.value, str):
        return expr.value
    if isinstance(expr, ast.Name) and len(constants.get(expr.id, ())) == 1:
        return next(iter(constants[expr.id]))
    if isinstance(expr, ast.BinOp) and isinstance(expr.op, ast.Add):
        left, right = _literal(expr.left, constants), _literal(expr.right, constants)
        return None if left is None or right is None else left + right
    return None


def _literal_or_absent(expr):
    try:
        return ABSENT if expr is None else ast.literal_eval(expr)
    except ValueError:
        return ABSENT


def _private_keys(path: str, name: str) -> dict:
    """{key: default} of a module-level dict literal or of the fields of a dataclass."""
    tree = ast.parse((PY / path).read_text())
    for n in tree.body:
        if isinstance(n, ast.Assign) and any(getattr(t, "id", None) == name for t in n.targets):
            assert isinstance(n.value, ast.Dict), f"{path}: {name} is not a dict literal"
            return {
                k.value: _literal_or_absent(v)
                for k, v in zip(n.value.keys, n.value.values, strict=True)
            }
        if isinstance(n, ast.ClassDef) and n.name == name:
            fields = [s for s in n.body if isinstance(s, ast.AnnAssign)]
            return {f.target.id: _literal_or_absent(f.value) for f in fields}
    raise AssertionError(f"{path}: no {name}")


def _default(call: ast.Call):
    """The literal default of a parameter read (second argument or `default=`), else absent."""
    arg = call.args[1] if len(call.args) > 1 else None
    arg = next((k.value for k in call.keywords if k.arg == "default"), arg)
    try:
        return ast.literal_eval(arg) if arg is not None else ABSENT
    except ValueError:  # an expression (a file path, another parameter): the page explains it
        return ABSENT


ABSENT = object()


def _message_types(tree) -> dict:
    """{class name: "package/Type"} of the file's message and service imports."""
    return {
        alias.asname or alias.name: f"{n.module.split('.')[0]}/{alias.name}"
        for n in ast.walk(tree)
        if isinstance(n, ast.ImportFrom) and n.module and n.module.endswith((".msg", ".srv"))
        for alias in n.names
    }


def python_uses(node: Node, defaults: dict | None = None, types: dict | None = None):
    """({kind: names}, {(kind, expression) the code builds at run time}); fills `defaults`
    {parameter: literal default} where the code gives one, and `types` {(kind, topic or
    service): "package/Type"} where the code names an imported message or service class."""
    defaults = {} if defaults is None else defaults
    types = {} if types is None else types
    uses = {k: set() for k in KINDS}
    runtime = set()
    for path, functions in node.python:
        tree = ast.parse((PY / path).read_text(), str(path))
        constants = _string_constants(tree)
        imported = _message_types(tree)
        scopes = (
            [tree]
            if functions is None
            else [n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name in functions]
        )
        assert functions is None or len(scopes) == len(functions), f"{path}: {functions}"
        for scope in scopes:
            for call in (n for n in ast.walk(scope) if isinstance(n, ast.Call)):
                name = _call_name(call)
                for kind, topic in IMPLIED_TOPICS.get(name, ()):
                    uses[kind].add(topic)
                if name in ROSPY_TOPIC_CALLS:
                    kind = ROSPY_TOPIC_CALLS[name]
                elif name in ROSPY_SERVICE_CALLS:
                    kind = ROSPY_SERVICE_CALLS[name]
                elif name in ("get_param", "has_param", "search_param"):
                    kind = "parameters"
                elif name == "set_param":
                    kind = "parameters_set"
                elif name in node.param_helpers and isinstance(call.func, ast.Name):
                    kind = "parameters"
                else:
                    continue
                if not call.args:
                    continue
                arg = call.args[0]
                value = _literal(arg, constants)
                if value is None:
                    runtime.add((kind, ast.unparse(arg)))
                    continue
                if name in node.param_helpers:
                    value = node.param_helpers[name] + value
                if kind == "parameters" and value == "~":  # the whole private namespace
                    assert node.private_keys, f"{path}: reads ~ whole; declare private_keys"
                    continue
                uses[kind].add(value)
                second = call.args[1] if len(call.args) > 1 else None
                if kind not in ("parameters", "parameters_set") and isinstance(second, ast.Name):
                    if second.id in imported:
                        types[(kind, value)] = imported[second.id]
                if kind == "parameters" and _default(call) is not ABSENT:
                    defaults[value] = _default(call)
    for path, name in node.private_keys:
        keys = _private_keys(path, name)
        uses["parameters"] |= {"~" + k for k in keys}
        defaults.update({"~" + k: v for k, v in keys.items() if v is not ABSENT})
    return uses, runtime


def _cpp_source(path: str) -> str:
    text = (REPO / path).read_text()
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    return re.sub(r"//[^\n]*", "", text)  # no string literal of these files holds "//"


CPP_CALLS = [
    (r"\b(\w+)\.subscribe\s*(?:<[^>(]*>)?\s*\(\s*([^,]+),", "subscribed"),
    (r"\b(\w+)\.advertise\s*<[^(]*?>\s*\(\s*([^,]+),", "published"),
    (r"\b(\w+)\.advertiseService\s*\(\s*([^,]+),", "services"),
    (r"\b(\w+)\.serviceClient\s*<[^(]*?>\s*\(\s*([^,)]+)", "services_called"),
    (
        r"\b(\w+)\.(?:getParam|hasParam|param|searchParam|getParamCached)\s*(?:<[^>(]*>)?\s*\(\s*([^,)]+)",
        "parameters",
    ),
    (r"\bros::param::(?:get|has|param)\s*\(\s*()([^,)]+)", "parameters"),
]
PRIVATE_HANDLES = ("pnh", "getPrivateNodeHandle()")
PUBLIC_HANDLES = ("nh", "getNodeHandle()", "")


CPP_HEADERS = REPO / "include" / "online_behavior_selection" / "controllers"


def _cpp_structs(text: str) -> dict:
    """{struct: ({member: initializer text or "" when default-constructed}, {member: type})}."""
    structs = {}
    for name, body in re.findall(r"\bstruct\s+(\w+)\s*(?::[^{]*)?\{(.*?)\n\};", text, re.S):
        values, types = {}, {}
        for statement in body.split(";"):
            statement = " ".join(statement.split())
            m = re.fullmatch(r"(?:[\w:]+::)?([\w<>:, ]+?)\s+(\w+)(?:\s*=\s*(.+))?", statement)
            if m and "(" not in m.group(1):
                types[m.group(2)] = m.group(1).split("::")[-1]
                values[m.group(2)] = m.group(3) or ""
        structs[name] = (values, types)
    return structs


def _cpp_value(text: str, member_type: str):
    """A C++ default initializer as a Python value (a number, string, bool or list)."""
    inf = "-std::numeric_limits<double>::infinity()"
    text = text.replace(inf, "-inf").replace(inf[1:], "inf")
    constant = re.fullmatch(r"[\w:]*Vector(\d)d::Constant\((.+)\)", text)
    if constant:
        return [float(constant.group(2))] * int(constant.group(1))
    if text.startswith(("{", "(")):
        return [float(x) for x in re.findall(r"-?\d+(?:\.\d+)?(?:e-?\d+)?", text.split("<<")[-1])]
    if text == "":
        return "" if "string" in member_type else [] if "vector" in member_type else ABSENT
    if text in ("true", "false"):
        return text == "true"
    if text.startswith('"'):
        return text.strip('"')
    return float(text)


def cpp_uses(node: Node, defaults: dict | None = None):
    defaults = {} if defaults is None else defaults
    uses = {k: set() for k in KINDS}
    runtime = set()
    headers = "".join(_cpp_source(h) for h in sorted(CPP_HEADERS.glob("*.h")))
    for path in node.cpp:
        text = _cpp_source(path)
        structs = _cpp_structs(headers + text)
        # The parameter defaults: p.get("key", &c.a.b) reads into member b of c.a, whose
        # initializer is the default. The roots are the reading function's locals (NodeConfig
        # c, and the CoreParams& k = c.core).
        functions = re.findall(r"^\S[^\n]*\{\n(.*?)^\}", text, re.S | re.M)
        reading = "".join(f for f in functions if re.search(r"\bParamReader\s+\w+\s*\(", f))
        roots = {v: t for t, v in re.findall(r"\b(?:\w+::)?([A-Z]\w*)&?\s+(\w+)\s*[;=]", reading)}
        readers = dict(re.findall(r"\bParamReader\s+(\w+)\s*\(\s*(\w+)\s*\)", text))
        reads = (
            rf'\b(?:{"|".join(readers) or "$^"})\.get(?:Vector)?\s*\(\s*"([^"]+)"\s*,\s*&([\w.]+)'
        )
        for key, target in re.findall(reads, reading):
            root, *members = target.split(".")
            struct = roots.get(root)
            assert struct in structs, f"{path}: {key} is read into {target}, of no known struct"
            for member in members[:-1]:
                struct = structs[struct][1][member]
            values, types = structs[struct]
            defaults["~" + key] = _cpp_value(values[members[-1]], types[members[-1]])
        # ParamReader p(pnh): p.get("key", ...) / p.getVector("key", ...) read ~key
        patterns = CPP_CALLS + [
            (rf"\b({r})\.get(?:Vector)?\s*\(\s*([^,)]+)", "parameters") for r in readers
        ]
        for pattern, kind in patterns:
            for handle, arg in re.findall(pattern, text):
                arg = arg.strip()
                handle = readers.get(handle, handle)
                if not re.fullmatch(r'"[^"]*"', arg):
                    runtime.add((kind, arg))
                    continue
                name = arg[1:-1]
                assert handle in PRIVATE_HANDLES + PUBLIC_HANDLES, f"{path}: node handle {handle}?"
                if handle in PRIVATE_HANDLES and not name.startswith("/"):
                    name = "~" + name
                uses[kind].add(name)
    return uses, runtime


def code_uses(node: Node, defaults: dict | None = None, types: dict | None = None):
    py, py_runtime = python_uses(node, defaults, types)
    cpp, cpp_runtime = cpp_uses(node, defaults)
    uses = {k: py[k] | cpp[k] for k in KINDS}
    built = py_runtime | cpp_runtime
    unknown = built - set(node.runtime)
    assert not unknown, f"{node.page}: names built at run time, not in the allowlist: {unknown}"
    stale = set(node.runtime) - built
    assert not stale, f"{node.page}: allowlist entries the code no longer has: {stale}"
    for (kind, _expr), name in node.runtime.items():
        if name is not None:
            uses[kind].add(name)
    return uses


# --- what the page lists -----------------------------------------------------------------------
ENTRY = re.compile(r"^- `([^`]+)` \(([^)]*(?:\([^)]*\)[^)]*)*)\) — \S")


def page_entries(page: str) -> dict:
    """{kind: {name: the parenthesised type (and default)}} of a page; malformed entries fail."""
    text = (PAGES / page).read_text()
    entries = {k: {} for k in KINDS}
    kind = None
    for number, line in enumerate(text.splitlines(), 1):
        heading = re.match(r"^## (.+?)\s*$", line)
        if heading:
            kind = SECTIONS.get(heading.group(1))
            continue
        if kind is None or not line.startswith("- `"):
            continue
        m = ENTRY.match(line)
        assert m, f"{page}:{number}: not `- `name` (type) — meaning`: {line}"
        name, paren = m.groups()
        assert name not in entries[kind], f"{page}:{number}: {name} listed twice"
        if kind == "parameters":
            assert "default" in paren, f"{page}:{number}: parameter {name} without its default"
        entries[kind][name] = paren
    return entries


# --- the tests ---------------------------------------------------------------------------------
@pytest.mark.parametrize("node_name", sorted(NODES))
def test_page_lists_what_the_code_uses(node_name):
    node = NODES[node_name]
    assert (PAGES / node.page).is_file(), f"{node_name}: no page doc/nodes/{node.page}"
    uses = code_uses(node)
    listed = page_entries(node.page)
    problems = []
    for kind in KINDS:
        section = next(s for s, k in SECTIONS.items() if k == kind)
        for name in sorted(uses[kind] - set(listed[kind])):
            problems.append(f"{node_name}: doc/nodes/{node.page} ({section}) lacks `{name}`")
        for name in sorted(set(listed[kind]) - uses[kind]):
            problems.append(
                f"{node_name}: doc/nodes/{node.page} ({section}) lists `{name}`, "
                "which the code does not use"
            )
    assert not problems, "\n".join(problems)


def test_runtime_names_are_the_code_defaults():
    """An allowlisted name is a literal of the node's sources (a default that moved fails)."""
    for node_name, node in NODES.items():
        sources = "".join((PY / p).read_text() for p, _ in node.python)
        sources += "".join((REPO / p).read_text() for p in node.cpp)
        for name in node.runtime.values():
            if name is not None and not name.startswith("<"):
                assert f'"{name}"' in sources, f"{node_name}: {name} is not in its code"


def test_every_script_node_has_a_page_and_the_index_links_them():
    for script in sorted((REPO / "scripts").iterdir()):
        m = re.search(r"from ([\w.]+) import", script.read_text())
        assert m, f"scripts/{script.name}: not a one-line entry point"
        module = REPO / "src" / (m.group(1).replace(".", "/") + ".py")
        is_node = "init_node" in module.read_text() or script.name in NODES
        if is_node:
            assert script.name in NODES or script.name in NOT_NODES, (
                f"scripts/{script.name} starts a ROS node: give it a page in doc/nodes/"
            )
        else:
            assert script.name in NOT_NODES, f"scripts/{script.name}: page or NOT_NODES entry"
    index = (PAGES / "README.md").read_text()
    for node in NODES.values():
        assert f"]({node.page})" in index, f"doc/nodes/README.md does not link {node.page}"
    pages = {p.name for p in PAGES.glob("*.md")} - {"README.md"}
    assert pages == {n.page for n in NODES.values()}, pages ^ {n.page for n in NODES.values()}


def _page_value(text: str):
    """A page's default as a Python value: `""`, true/false, a number, a [list], else text."""
    if text == '""':
        return ""
    if text in ("true", "false"):
        return text == "true"
    if text.startswith("[") and text.endswith("]"):
        items = [x.strip() for x in text[1:-1].split(",") if x.strip()]
        try:
            return [float(x) for x in items]
        except ValueError:
            return items
    try:
        return float(text)
    except ValueError:
        return text


def _same(page, code) -> bool:
    if isinstance(code, bool) or isinstance(page, bool):
        return page is code
    if isinstance(code, int | float):
        return isinstance(page, float) and page == float(code)
    if isinstance(code, list | tuple):
        return (
            isinstance(page, list)
            and [float(x) if isinstance(x, int | float) else x for x in code] == page
        )
    return page == code


@pytest.mark.parametrize("node_name", sorted(NODES))
def test_page_defaults_are_the_code_defaults(node_name):
    """Where the code gives a literal default, the page's `default` is it (the first one, when
    the page also gives a shipped configuration's value)."""
    node = NODES[node_name]
    defaults: dict = {}
    code_uses(node, defaults)
    listed = page_entries(node.page)["parameters"]
    wrong = []
    for name, code in sorted(defaults.items(), key=lambda item: item[0]):
        m = re.search(r"default `([^`]*)`", listed.get(name, ""))
        if code is ABSENT or name not in listed:
            continue
        if not m or not _same(_page_value(m.group(1)), code):
            wrong.append(f"{name}: code {code!r}, page {m.group(1) if m else 'none'!r}")
    assert not wrong, f"{node_name}: doc/nodes/{node.page} defaults: " + "; ".join(wrong)


def test_page_types_are_the_code_types():
    """Where the code names an imported message or service class, the page's type is it."""
    checked = 0
    for node_name, node in sorted(NODES.items()):
        types: dict = {}
        code_uses(node, types=types)
        listed = page_entries(node.page)
        for (kind, name), expected in sorted(types.items()):
            paren = listed[kind].get(name, "")
            assert re.match(rf"{re.escape(expected)}\b", paren), (
                f"{node_name}: doc/nodes/{node.page}: `{name}` is {expected}, page says ({paren})"
            )
            checked += 1
    assert checked > 40, f"only {checked} types checked: the import parsing broke"


def test_remaps_a_page_names_are_in_a_launch_file():
    """ "Remapped to `X`" on an entry `name` is a <remap from="name" to="X"/> of launch/."""
    remaps = set()
    for launch in sorted((REPO / "launch").glob("*.launch")):
        remaps |= set(re.findall(r'<remap\s+from="([^"]+)"\s+to="([^"]+)"', launch.read_text()))
    checked = 0
    for node in NODES.values():
        for line in (PAGES / node.page).read_text().splitlines():
            m = re.match(r"^- `([^`]+)` .*[Rr]emapped to `([^`]+)`", line)
            if m:
                assert m.groups() in remaps, (
                    f"doc/nodes/{node.page}: no launch file remaps {m.groups()}"
                )
                checked += 1
    assert checked >= 10, f"only {checked} remaps checked"
