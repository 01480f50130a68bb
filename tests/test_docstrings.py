"""Every public object of covplan has a numpydoc docstring that numpydoc's own validator accepts.

What is checked
---------------
The objects are those a user can reach: every public covplan module (no part of
its dotted name starts with ``_``) is imported, and each name in its ``__all__``
that is a function or a class defined in covplan is checked once (under the
module that defines it, so a re-export is not checked twice), together with
the public methods (functions, class and static methods) a class and its
covplan base classes define. :func:`numpydoc.validate.validate` runs on each; the test fails on the
codes in :data:`CHECKS`. A dataclass may list its fields under "Attributes"
(a record the planners return) or "Parameters": every field is in one of
them. Properties get the summary checks only (:data:`PROPERTY_CHECKS`): they
are read as attributes and have no parameters, returns or examples of their
own.

Beside numpydoc, one check of our own (read from the source with ``ast``): a
function whose body contains a ``raise`` statement (other than a bare
re-raise) documents it in a "Raises" section; for a class, a ``raise`` in its
``__init__`` or ``__post_init__`` is documented in the class docstring.

The rule for types: in the signature only
-----------------------------------------
Parameters are listed by name with a description and no type (the
annotations in the signature are the types, and the API pages show them); a
"Returns" section opens with the returned type (or names the values of a
tuple). So numpydoc's PR04 ("parameter has no type") and PR05 are not in the
set; PR06 (a type spelled ``integer`` rather than ``int``) applies only where a
docstring does give a type.
"""

from __future__ import annotations

import ast
import dataclasses
import importlib
import inspect
import pkgutil
import textwrap

import pytest
from numpydoc.docscrape import NumpyDocString
from numpydoc.validate import validate

import covplan

#: numpydoc codes that fail the test: no docstring; summary (present, capital,
#: full stop, infinitive); unknown or misordered sections; every parameter
#: documented, no unknown ones, in order, each with a description; a "Returns"
#: (or "Yields") section with a description; an "Examples" section.
CHECKS = frozenset(
    {
        "GL06",
        "GL07",
        "GL08",
        "SS01",
        "SS02",
        "SS03",
        "SS05",
        "PR01",
        "PR02",
        "PR03",
        "PR06",
        "PR07",
        "PR10",
        "RT01",
        "RT02",
        "RT03",
        "EX01",
        "YD01",
    }
)

#: The codes checked on a property.
PROPERTY_CHECKS = frozenset({"GL08", "SS01", "SS02", "SS03"})


def _public_modules() -> list:
    mods = [covplan]
    for info in pkgutil.walk_packages(covplan.__path__, "covplan."):
        if not any(part.startswith("_") for part in info.name.split(".")[1:]):
            mods.append(importlib.import_module(info.name))
    return mods


def _members(cls: type) -> list[tuple[str, object, str]]:
    out = []
    fields = {f.name for f in dataclasses.fields(cls)} if dataclasses.is_dataclass(cls) else set()
    for name, attr in vars(cls).items():
        if name.startswith("_") or name in fields:  # a field's default is not a method
            continue
        if isinstance(attr, property):
            out.append((name, attr.fget, "property"))
        elif isinstance(attr, (classmethod, staticmethod)):
            out.append((name, attr.__func__, "function"))
        elif inspect.isfunction(attr):
            out.append((name, attr, "function"))
    return out


def public_objects() -> list[tuple[str, object, str]]:
    """``(dotted name, object, kind)`` of every public function, class and method."""
    seen: dict[str, tuple[str, object, str]] = {}
    for mod in _public_modules():
        for name in getattr(mod, "__all__", []):
            obj = getattr(mod, name)
            if not (inspect.isfunction(obj) or inspect.isclass(obj)):
                continue
            if not getattr(obj, "__module__", "").startswith("covplan"):
                continue
            key = f"{obj.__module__}.{obj.__qualname__}"
            if key in seen:
                continue
            seen[key] = (key, obj, "class" if inspect.isclass(obj) else "function")
            if inspect.isclass(obj):  # its methods, and those it inherits from covplan classes
                taken: set[str] = set()
                for cls in obj.__mro__:
                    if not cls.__module__.startswith("covplan"):
                        continue
                    where = f"{cls.__module__}.{cls.__qualname__}"
                    for mname, fn, kind in _members(cls):
                        if mname not in taken:  # not overridden by a class before it
                            seen[f"{where}.{mname}"] = (f"{where}.{mname}", fn, kind)
                    taken.update(vars(cls))
    return sorted(seen.values())


OBJECTS = public_objects()


def test_the_check_covers_the_public_api():
    names = {key for key, _, _ in OBJECTS}
    assert len(OBJECTS) > 50
    for key in (
        "covplan.grid.grid_from_boundary",
        "covplan.planners.plan_coverage",
        "covplan.plan.Plan",
        "covplan._errors.CovplanInputError",
        "covplan.batch.run.run_batch",
    ):
        assert key in names


def _raises(fn: object) -> bool:
    """Whether the source of ``fn`` has a ``raise`` with an exception (not in nested defs)."""
    try:
        src = textwrap.dedent(inspect.getsource(inspect.unwrap(fn)))
    except (OSError, TypeError):
        return False
    tree = ast.parse(src)
    (top,) = tree.body
    stack = list(ast.iter_child_nodes(top))
    while stack:
        node = stack.pop()
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef, ast.Lambda)):
            continue
        if isinstance(node, ast.Raise) and node.exc is not None:
            return True
        stack.extend(ast.iter_child_nodes(node))
    return False


def _fields(cls: type) -> set[str]:
    return {f.name for f in dataclasses.fields(cls) if f.init}


def _documented(obj: object) -> set[str]:
    """The names in the "Parameters" and "Attributes" sections (``a, b`` counts both)."""
    doc = NumpyDocString(inspect.getdoc(obj) or "")
    names = set()
    for section in ("Parameters", "Attributes"):
        for item in doc[section]:
            names.update(n.strip().lstrip("*") for n in item.name.split(","))
    return names


def _has_raises_section(obj: object) -> bool:
    doc = inspect.getdoc(obj) or ""
    return "\nRaises\n------" in f"\n{doc}"


@pytest.mark.parametrize(("key", "obj", "kind"), OBJECTS, ids=[k for k, _, _ in OBJECTS])
def test_numpydoc(key, obj, kind):
    checks = PROPERTY_CHECKS if kind == "property" else CHECKS
    result = validate(key)
    if kind == "class" and dataclasses.is_dataclass(obj):
        # a record's fields may be listed under "Attributes" rather than "Parameters"
        checks = checks - {"PR01"}
        missing = _fields(obj) - _documented(obj)
        assert not missing, f"{key}: fields {sorted(missing)} not documented"
    errors = [f"{code} {msg}" for code, msg in result["errors"] if code in checks]
    assert errors == [], f"{key}:\n  " + "\n  ".join(errors)


@pytest.mark.parametrize(("key", "obj", "kind"), OBJECTS, ids=[k for k, _, _ in OBJECTS])
def test_a_function_that_raises_says_what(key, obj, kind):
    if kind == "class":
        bodies = [vars(obj)[m] for m in ("__init__", "__post_init__") if m in vars(obj)]
    else:
        bodies = [obj]
    if any(_raises(b) for b in bodies):
        assert _has_raises_section(obj), f"{key} raises but has no 'Raises' section"
