"""``bt new leaf-package``: a pip-installable package with one leaf, its entry point, a test, a tree and a scenario.

The files come from the templates in ``bt/scaffold/templates/`` (package data), filled in with
:class:`string.Template` (``$name`` placeholders, so the ``{key}`` references of the trees stay as written).
The package also gets ``bt.schema.json``, the editor schema of the installed leaves plus the new one, which
its YAML files name in their first line.
"""

from __future__ import annotations

import json
import keyword
import os
import re
import string
from dataclasses import dataclass, field
from importlib import resources

from bt.catalog import CONTROL
from bt.registry import PluginError, Registry, default_registry

DEFAULT_LEAF = "Countdown"
_DIST_RE = re.compile(r"^[A-Za-z][A-Za-z0-9]*([-_.][A-Za-z0-9]+)*$")  # a PEP 508 name, starting with a letter
_TAG_RE = re.compile(r"^[A-Z][A-Za-z0-9]*$")

# template -> path in the package ($module and $leaf_module are filled in)
FILES = {
    "pyproject.toml.tmpl": "pyproject.toml",
    "README.md.tmpl": "README.md",
    "gitignore.tmpl": ".gitignore",
    "init.py.tmpl": "src/$module/__init__.py",
    "leaf.py.tmpl": "src/$module/$leaf_module.py",
    "test_leaf.py.tmpl": "tests/test_$leaf_module.py",
    "tree.yaml.tmpl": "trees/$leaf_module.yaml",
    "scenario.yaml.tmpl": "trees/${leaf_module}_scenario.yaml",
}


class ScaffoldError(Exception):
    """The package cannot be created (a bad name, a taken tag, an existing directory)."""


@dataclass
class Scaffold:
    """What :func:`create_leaf_package` wrote."""

    root: str
    module: str
    tag: str
    files: list[str] = field(default_factory=list)


def _snake(tag: str) -> str:
    return re.sub(r"(?<=[a-z0-9])([A-Z])", r"_\1", tag).lower()


def create_leaf_package(name: str, directory: str = ".", leaf: str | None = None,
                        registry: Registry | None = None) -> Scaffold:
    """Write the package ``name`` (a distribution name such as ``my-leaves``) into ``directory/name``.

    Args:
        name: The distribution name; the import name is it with ``-`` and ``.`` as ``_``.
        directory: Where the package directory is created.
        leaf: The leaf's tag and class name (CamelCase); default ``Countdown``.
        registry: The leaves already installed, to refuse a taken tag (default: the installed ones).

    Returns:
        The package root and the files written.

    Raises:
        ScaffoldError: A name that is not a package name, a tag that is taken or not CamelCase, or an
            existing, non-empty target directory.
    """
    if not _DIST_RE.match(name):
        raise ScaffoldError(f"'{name}' is not a package name (letters, digits, and -, _ or . between them)")
    module = re.sub(r"[-.]", "_", name).lower()
    if keyword.iskeyword(module) or module in ("bt", "behaviours", "skills"):
        raise ScaffoldError(f"the import name '{module}' is taken; choose another package name")
    tag = leaf or DEFAULT_LEAF
    if not _TAG_RE.match(tag):
        raise ScaffoldError(f"leaf tag '{tag}' must be CamelCase letters and digits (it is the class name)")
    registry = registry or default_registry()
    if tag in CONTROL or tag in registry:
        owner = "a built-in control node" if tag in CONTROL else f"registered by {registry[tag].source}"
        raise ScaffoldError(f"leaf tag '{tag}' is {owner}; choose another with --leaf")
    root = os.path.join(directory, name)
    if os.path.exists(root) and (not os.path.isdir(root) or os.listdir(root)):
        raise ScaffoldError(f"{root} already exists and is not empty")
    values = {"dist": name, "module": module, "tag": tag, "leaf_module": _snake(tag)}
    templates = resources.files("bt.scaffold") / "templates"
    scaffold = Scaffold(root=root, module=module, tag=tag)
    for template, target in FILES.items():
        path = os.path.join(root, string.Template(target).substitute(values))
        text = string.Template((templates / template).read_text(encoding="utf-8")).substitute(values)
        _write(path, text)
        scaffold.files.append(path)
    leaf_file = os.path.join(root, "src", module, f"{values['leaf_module']}.py")
    schema_path = os.path.join(root, "bt.schema.json")
    _write(schema_path, json.dumps(_schema_with(registry, leaf_file), indent=2) + "\n")
    scaffold.files.append(schema_path)
    return scaffold


def _schema_with(registry: Registry, leaf_file: str) -> dict:
    from bt.schema import json_schema

    with_leaf = Registry()
    for info in registry.leaves():
        with_leaf.register(info.cls, info.source)
    try:
        with_leaf.load_plugin(leaf_file)
    except PluginError as exc:  # the template itself is broken: a bug of bt, not of the user's input
        raise RuntimeError(f"the scaffolded leaf does not load: {exc}") from exc
    return json_schema(with_leaf)


def _write(path: str, text: str) -> None:
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w", encoding="utf-8") as handle:
        handle.write(text)
