"""Text and Graphviz renderings of validated trees (no simulator needed)."""

from __future__ import annotations

from typing import Any

from bt.spec import AgentSpec, Const, NodeSpec, Ref

_SYMBOL = {"Sequence": "->", "Selector": "?", "Parallel": "=>", "SubTree": "[]"}


def _binding_text(binding: Any) -> str:
    if isinstance(binding, Ref):
        return "{" + binding.key + "}"
    if isinstance(binding, Const):
        value = binding.value
        if hasattr(value, "tolist"):
            value = value.tolist()
        if hasattr(value, "value") and hasattr(value, "name"):
            value = value.value
        return repr(value)
    return str(binding)


def _params_text(node: NodeSpec) -> str:
    parts = []
    for key, value in node.params.items():
        if value is None or key == "id":
            continue
        if hasattr(value, "value") and hasattr(value, "name"):
            value = value.value
        if isinstance(value, Ref):
            value = "{" + value.key + "}"
        parts.append(f"{key}={value}")
    for port, binding in node.ports.items():
        parts.append(f"{port}={_binding_text(binding)}")
    return ", ".join(parts)


def ascii_tree(agent: AgentSpec) -> str:
    """An indented drawing of an agent's tree with parameters and port bindings."""
    lines = [f"{agent.name}  ({agent.tree_file})"]

    def visit(node: NodeSpec, prefix: str, last: bool) -> None:
        branch = "`-- " if last else "|-- "
        symbol = _SYMBOL.get(node.tag, "")
        title = node.label if node.label == node.tag else f"{node.label} <{node.tag}>"
        head = f"{symbol} {title}" if symbol else title
        params = _params_text(node)
        lines.append(f"{prefix}{branch}{head}" + (f"  [{params}]" if params else ""))
        extension = "    " if last else "|   "
        for i, child in enumerate(node.children):
            visit(child, prefix + extension, i == len(node.children) - 1)

    visit(agent.root, "", True)
    return "\n".join(lines)


def dot_graph(agents: list[AgentSpec]) -> str:
    """A Graphviz digraph of the agents' trees (one cluster per agent)."""
    shapes = {"composite": "box", "decorator": "diamond", "leaf": "ellipse", "subtree": "box3d"}
    out = ["digraph bt {", "  rankdir=TB;", '  node [fontname="Helvetica", fontsize=10];']
    counter = 0
    for agent in agents:
        out.append(f'  subgraph "cluster_{agent.name}" {{')
        out.append(f'    label="{agent.name}";')
        ids: dict[int, str] = {}
        for node in agent.root.walk():
            counter += 1
            ids[id(node)] = f"n{counter}"
            label = node.label if node.label == node.tag else f"{node.label}\\n<{node.tag}>"
            params = _params_text(node).replace('"', "'")
            if params:
                label += "\\n" + params
            out.append(f'    n{counter} [label="{label}", shape={shapes.get(node.kind, "box")}];')
        for node in agent.root.walk():
            for child in node.children:
                out.append(f"    {ids[id(node)]} -> {ids[id(child)]};")
        out.append("  }")
    out.append("}")
    return "\n".join(out)
