"""grandis: the work-energy theory of forced silo discharge (Pugnaloni, Madrid, Darias,
arXiv:2509.04368) from Python: the scene, the closed forms, the discharge M(t), Q(t), a DEM
silo and fits, with NumPy arrays. SI units. See docs/python.md.

The compiled extension (grandis._grandis) holds the code; this package re-exports it and
gives its classes and functions the signatures of the type stubs (__init__.pyi), so that
inspect.signature, help() and editors see the parameters.
"""

import ast as _ast
import inspect as _inspect
import os as _os

try:
    from . import _grandis
except ImportError as _error:  # a source tree without the compiled extension
    raise ImportError(
        "grandis: the compiled extension grandis._grandis is missing or does not load "
        f"({_error}); install the package (pip install . --no-build-isolation) or build the "
        "CMake target grandis_python and put <build>/python on PYTHONPATH") from _error

__version__ = _grandis.__version__

__all__ = sorted(name for name in dir(_grandis) if not name.startswith("_"))
globals().update({name: getattr(_grandis, name) for name in __all__})
for _name in __all__:  # grandis.Scene, not grandis._grandis.Scene, in reprs and pickles
    if isinstance(globals()[_name], type) and globals()[_name].__module__ == _grandis.__name__:
        globals()[_name].__module__ = __name__


class _Aliases(_ast.NodeTransformer):
    """Replaces the stub's private type aliases (_Real, ...) by what they stand for."""

    def __init__(self, aliases):
        self.aliases = aliases

    def visit_Name(self, node):
        return self.visit(self.aliases[node.id]) if node.id in self.aliases else node


def _annotation(node, aliases):
    return _ast.unparse(_Aliases(aliases).visit(node)) if node is not None else _inspect.Parameter.empty


def _signature(nodes, drop_first, aliases):
    """An inspect.Signature from a stub's definitions of one function (ast.FunctionDef; several
    for @overload: the first one's parameters, each annotated with the union of the overloads')."""
    kind = _inspect.Parameter

    def parameters(node):
        a = node.args
        positional = a.posonlyargs + a.args
        defaults = [None] * (len(positional) - len(a.defaults)) + list(a.defaults)
        out = []
        for i, (arg, default) in enumerate(zip(positional, defaults)):
            out.append((arg, kind.POSITIONAL_ONLY if i < len(a.posonlyargs) else kind.POSITIONAL_OR_KEYWORD, default))
        if a.vararg is not None:
            out.append((a.vararg, kind.VAR_POSITIONAL, None))
        out += [(arg, kind.KEYWORD_ONLY, default) for arg, default in zip(a.kwonlyargs, a.kw_defaults)]
        if a.kwarg is not None:
            out.append((a.kwarg, kind.VAR_KEYWORD, None))
        return out

    def union(texts):
        texts = list(dict.fromkeys(t for t in texts if t is not kind.empty))
        return kind.empty if not texts else texts[0] if len(texts) == 1 else " | ".join(texts)

    variants = [parameters(node) for node in nodes]
    params = []
    for j, (arg, k, default) in enumerate(variants[0]):
        annotation = union(_annotation(v[j][0].annotation, aliases) for v in variants if j < len(v))
        value = kind.empty if default is None else _ast.literal_eval(default)
        params.append(kind(arg.arg, k, default=value, annotation=annotation))
    if drop_first:
        params = params[1:]
    returns = union(_annotation(node.returns, aliases) for node in nodes)
    return _inspect.Signature(params, return_annotation=returns)


def _forward(target, name, qualname, signature):
    """A Python function that calls target (a compiled function) and has a signature."""
    def function(*args, **kwargs):
        return target(*args, **kwargs)
    function.__name__ = name
    function.__qualname__ = qualname
    function.__module__ = __name__
    function.__doc__ = target.__doc__
    function.__signature__ = signature
    function.__wrapped__ = target
    return function


def _decorated(node, name):
    return any(isinstance(d, _ast.Name) and d.id == name for d in node.decorator_list)


def _definitions(body):
    """The functions of a stub's body by name, in order (an overloaded one has several)."""
    out = {}
    for node in body:
        if isinstance(node, _ast.FunctionDef) and not _decorated(node, "property"):
            out.setdefault(node.name, []).append(node)
    return out


def _apply_stubs():
    """Signatures from __init__.pyi: a class's __init__ becomes the class's __signature__, a
    module function or a public method a thin Python function that forwards to the compiled one."""
    try:
        with open(_os.path.join(_os.path.dirname(__file__), "__init__.pyi"), encoding="utf-8") as f:
            tree = _ast.parse(f.read())
    except OSError:  # no stubs (a copy without them): the compiled objects as they are
        return
    aliases = {node.targets[0].id: node.value for node in tree.body
               if isinstance(node, _ast.Assign) and isinstance(node.targets[0], _ast.Name)
               and node.targets[0].id.startswith("_")}
    namespace = globals()
    for name, nodes in _definitions(tree.body).items():
        if callable(namespace.get(name)):
            namespace[name] = _forward(namespace[name], name, name, _signature(nodes, False, aliases))
    for node in tree.body:
        if not (isinstance(node, _ast.ClassDef) and isinstance(namespace.get(node.name), type)):
            continue
        cls = namespace[node.name]
        for name, nodes in _definitions(node.body).items():
            if name == "__init__":
                cls.__signature__ = _signature(nodes, True, aliases)
                continue
            if name.startswith("_") or name not in cls.__dict__:
                continue
            static = _decorated(nodes[0], "staticmethod")
            target = cls.__dict__[name].__func__ if static else getattr(cls, name)
            forward = _forward(target, name, f"{node.name}.{name}", _signature(nodes, False, aliases))
            setattr(cls, name, staticmethod(forward) if static else forward)


_apply_stubs()
del _ast, _inspect, _os, _Aliases, _annotation, _signature, _forward, _decorated, _definitions, _apply_stubs, _name
