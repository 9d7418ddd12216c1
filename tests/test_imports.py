"""No import cycle among the modules of empower_rl/: the graph of every ``import`` each
module can execute (function-level ones included, ``if TYPE_CHECKING:`` blocks left out, as
they never run), parsed with ``ast``, is acyclic."""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent / "empower_rl"


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {module_name(p): p for p in PACKAGE.rglob("*.py")}


def _runs(node: ast.AST) -> list[ast.AST]:
    """The statements under ``node`` that can execute: all but ``if TYPE_CHECKING:`` bodies."""
    out = []
    for child in ast.iter_child_nodes(node):
        if isinstance(child, ast.If) and "TYPE_CHECKING" in ast.unparse(child.test):
            out.extend(child.orelse)
            continue
        out.append(child)
    return out


def imports(name: str) -> set[str]:
    """The empower_rl modules that module ``name`` imports (``from pkg import sub`` names the
    submodule ``pkg.sub`` when there is one, else ``pkg``)."""
    path = MODULES[name]
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found, todo = set(), [ast.parse(path.read_text())]
    while todo:
        node = todo.pop()
        todo.extend(_runs(node))
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:  # relative: from . import x, from ..a import b
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*anchor, *([base] if base else [])])
            for alias in node.names:
                sub = f"{base}.{alias.name}"
                found.add(sub if sub in MODULES else base)
    return {m for m in found if m in MODULES and m != name}


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of ``graph`` as ``[a, b, ..., a]``, or None (depth-first search)."""
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        path.append(node)
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                return path[path.index(nxt):] + [nxt]
            if nxt not in state and (cycle := visit(nxt)):
                return cycle
        path.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state and (cycle := visit(node)):
            return cycle
    return None


def test_the_parser_sees_function_level_and_relative_imports():
    assert "empower_rl.checkpoint" in imports("empower_rl.train")  # from empower_rl import checkpoint
    assert "empower_rl.build" in imports("empower_rl.analysis.runs")  # inside a function
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": set()}) is None


def test_no_import_cycle_among_empower_rl_modules():
    graph = {name: imports(name) for name in MODULES}
    cycle = find_cycle(graph)
    assert cycle is None, "import cycle: " + " -> ".join(cycle)


def test_config_and_checkpoint_share_their_error_type_through_errors():
    from empower_rl import checkpoint, config, errors

    assert config.ConfigError is checkpoint.ConfigError is errors.ConfigError
    assert imports("empower_rl.errors") == set()
    assert "empower_rl.config" not in imports("empower_rl.checkpoint")


def test_action_bounds_lives_in_a_leaf_that_its_users_import_without_envs():
    """``spaces`` imports no empower_rl module, so the actor factory, the empowerment reward and
    DDPG+HER read the action box without importing ``envs`` (and the task suite behind it), and
    no cycle can close through it; ``from empower_rl.envs import action_bounds`` still works."""
    from empower_rl import envs, spaces

    assert imports("empower_rl.spaces") == set()
    for user in ("empower_rl.nets", "empower_rl.rewards.empowerment", "empower_rl.algorithms.ddpg_her"):
        assert "empower_rl.spaces" in imports(user) and "empower_rl.envs" not in imports(user), user
    assert envs.action_bounds is spaces.action_bounds


def test_the_library_never_imports_the_tools():
    """``empower_rl.analysis`` (the command-line tools) imports the library, never the reverse."""
    library = [name for name in MODULES if not name.startswith("empower_rl.analysis")]
    reach = {name: sorted(m for m in imports(name) if m.startswith("empower_rl.analysis")) for name in library}
    assert {name: tools for name, tools in reach.items() if tools} == {}
