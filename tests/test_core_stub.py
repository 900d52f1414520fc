"""The type stubs `python/tubdrum/_core.pyi` match the extension: the same functions and Machine
methods, with the same parameter names in the same order (a light stand-in for mypy.stubtest)."""

import ast
import inspect
from pathlib import Path

import tubdrum
from tubdrum import _core

STUB = Path(tubdrum.__file__).with_name("_core.pyi")


def _stub_signatures():
    tree = ast.parse(STUB.read_text())
    funcs, classes = {}, {}
    for node in tree.body:
        if isinstance(node, ast.FunctionDef):
            funcs[node.name] = [a.arg for a in node.args.args]
        if isinstance(node, ast.ClassDef) and not node.bases:  # classes with bases are TypedDict result types
            methods = classes.setdefault(node.name, {})
            for f in node.body:
                if isinstance(f, ast.FunctionDef):
                    methods[f.name] = [a.arg for a in f.args.args if a.arg != "self"]
    return funcs, classes


def _params(obj):
    return [p for p in inspect.signature(obj).parameters if p not in ("self", "$self")]


def test_every_function_and_method_is_stubbed_with_its_parameters():
    funcs, classes = _stub_signatures()
    real_classes = {n: o for n, o in vars(_core).items() if isinstance(o, type) and not n.startswith("_")}
    real_funcs = {n: o for n, o in vars(_core).items() if callable(o) and not n.startswith("_") and n not in real_classes}
    assert set(funcs) == set(real_funcs), (set(funcs) ^ set(real_funcs))
    for name, obj in real_funcs.items():
        assert funcs[name] == _params(obj), name
    assert set(classes) == set(real_classes), (set(classes) ^ set(real_classes))
    for cname, cls in real_classes.items():
        methods = classes[cname]
        # a class's constructor is stubbed as __init__ (the extension's signature is the class's)
        if "__init__" in methods:
            assert methods["__init__"] == _params(cls), cname
        real_methods = {n: getattr(cls, n) for n in dir(cls) if not n.startswith("_")}
        stubbed = {n for n in methods if not n.startswith("_")}
        assert stubbed == set(real_methods), (cname, stubbed ^ set(real_methods))
        for name, obj in real_methods.items():
            if callable(obj):
                assert methods[name] == _params(obj), (cname, name)


def test_machine_methods_show_the_analysis_parameters():
    """help(Machine.unbalance_response) shows the parameters (not *args, **kwargs), and each
    delegating method has the module function's parameters and defaults, machine left out."""
    from tubdrum import audit, harmonic, modal, sweep, transient

    pairs = {
        "modes": modal.gyroscopic_modes, "campbell": modal.campbell, "connectivity": modal.connectivity,
        "unbalance_response": harmonic.unbalance_response, "sweep": sweep.sweep, "monte_carlo": sweep.monte_carlo,
        "simulate": transient.simulate, "audit": audit.audit,
    }
    for name, func in pairs.items():
        meth = inspect.signature(getattr(tubdrum.Machine, name)).parameters
        fn = inspect.signature(func).parameters
        assert not any(p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD) for p in meth.values()), name
        assert list(meth)[1:] == list(fn)[1:], name
        for p in list(fn)[1:]:
            assert meth[p].default == fn[p].default and meth[p].kind == fn[p].kind, (name, p)
