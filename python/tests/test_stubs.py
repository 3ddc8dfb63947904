"""The type stub python/dcarc/_dcarc.pyi describes the extension as built:
every class, method and property in one is in the other, and every public
item has a docstring (what help() and an IDE show)."""

import ast
import inspect
import pathlib

import dcarc
from dcarc import _dcarc

STUB = pathlib.Path(dcarc.__file__).with_name("_dcarc.pyi")


def stub_items():
    tree = ast.parse(STUB.read_text())
    classes, functions = {}, set()
    for node in tree.body:
        if isinstance(node, ast.ClassDef):
            classes[node.name] = {
                n.name for n in node.body if isinstance(n, ast.FunctionDef) and not n.name.startswith("__")
            } | {
                n.target.id for n in node.body if isinstance(n, ast.AnnAssign)
            }
        elif isinstance(node, ast.FunctionDef):
            functions.add(node.name)
    return classes, functions


def runtime_members(cls):
    return {n for n in dir(cls) if not n.startswith("_")} - set(dir(Exception)) if issubclass(
        cls, BaseException
    ) else {n for n in dir(cls) if not n.startswith("_")}


def test_every_stub_class_and_member_exists_and_vice_versa():
    classes, functions = stub_items()
    runtime_classes = {n for n, v in vars(_dcarc).items() if inspect.isclass(v) and not n.startswith("_")}
    assert set(classes) == runtime_classes
    for name, members in classes.items():
        cls = getattr(_dcarc, name)
        assert members == runtime_members(cls), name
    runtime_functions = {
        n for n, v in vars(_dcarc).items() if callable(v) and not inspect.isclass(v) and not n.startswith("_")
    }
    assert functions == runtime_functions


def test_every_public_item_has_a_docstring():
    for name in dcarc.__all__:
        obj = getattr(dcarc, name)
        if isinstance(obj, str):
            continue
        assert obj.__doc__ and len(obj.__doc__.strip()) > 20, name
        if inspect.isclass(obj) and not issubclass(obj, BaseException):
            for m in runtime_members(obj):
                attr = getattr(obj, m)
                assert getattr(attr, "__doc__", None), f"{name}.{m}"
