"""The layers, one way: the import graph of transition_detector and msg_bridge has no cycle, and nothing of
the core (every module but ``nodes/``, ``rostools/`` and the command-line dispatch ``cli``) imports them, rclpy or a
ROS message package (also inside a function: an import that runs later is an arrow too)."""
import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("transition_detector", "msg_bridge")
#: ROS distributions; and the two msg_bridge modules that import them
ROS = {"rclpy", "std_msgs", "sensor_msgs", "geometry_msgs", "lifecycle_msgs", "diagnostic_msgs", "rcl_interfaces",
       "builtin_interfaces", "launch", "launch_ros"}
ROS_SIDE_OF_MSG_BRIDGE = {"msg_bridge.conversions", "msg_bridge.qos"}
#: the dispatch may start the ROS side, inside the function of the command that needs it
DISPATCH = "transition_detector.cli"


def _modules() -> dict[str, Path]:
    out = {}
    for pkg in PACKAGES:
        for p in sorted((ROOT / pkg).rglob("*.py")):
            parts = list(p.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            out[".".join(parts)] = p
    return out


def _imports(name: str, path: Path, modules: dict) -> list[tuple[str, bool]]:
    """``(imported module, at module level)`` for every import in the file."""
    tree = ast.parse(path.read_text())
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    top_level = {id(n) for n in tree.body}
    for n in ast.walk(tree):  # an import under if/try at module level still runs at import time
        if isinstance(n, (ast.If, ast.Try)) and id(n) in top_level:
            top_level |= {id(c) for c in ast.walk(n)}
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(anchor + ([base] if base else []))
            targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in modules else base for a in node.names]
        else:
            continue
        out += [(t, id(node) in top_level) for t in targets]
    return out


def _graph():
    modules = _modules()
    return modules, {m: _imports(m, p, modules) for m, p in modules.items()}


#: the ROS side: the nodes, and the tools that start and watch them
ROS_SIDE = ("transition_detector.nodes", "transition_detector.rostools")


def _is_core(m: str) -> bool:
    return m.startswith("transition_detector") and not m.startswith(ROS_SIDE) and m != DISPATCH


def test_the_core_imports_no_ros_and_no_node():
    _, graph = _graph()
    bad = []
    for m, imps in graph.items():
        for t, top in imps:
            ros = t.split(".")[0] in ROS or t in ROS_SIDE_OF_MSG_BRIDGE
            if _is_core(m) and (ros or t.startswith(ROS_SIDE)):
                bad.append(f"{m} -> {t}")
            if m == DISPATCH and top and (ros or t.startswith(ROS_SIDE)):
                bad.append(f"{m} -> {t} at module level (import it in the command that needs it)")
    assert not bad, "\n".join(bad)


def test_no_import_cycle():
    modules, graph = _graph()
    edges = {m: sorted({t for t, _ in imps if t in modules and t != m}) for m, imps in graph.items()}
    # Tarjan's strongly connected components
    index, low, stack, on, sccs = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in edges[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                sccs.append(sorted(comp))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    # a package's __init__ re-exporting its submodules is not a cycle of design: drop those arrows and look again
    assert not [c for c in sccs if not _only_through_init(c, edges)], sccs


def _only_through_init(comp: list[str], edges: dict) -> bool:
    """True when the cycle closes only through a package ``__init__`` importing its own submodules."""
    inits = {m for m in comp if any(k.startswith(m + ".") for k in comp)}
    sub = {m: [w for w in edges[m] if w in comp and w not in inits] for m in comp if m not in inits}
    seen = set()

    def cyclic(v, path):
        if v in path:
            return True
        if v in seen:
            return False
        seen.add(v)
        return any(cyclic(w, path | {v}) for w in sub.get(v, ()))

    return not any(cyclic(v, frozenset()) for v in sub)
