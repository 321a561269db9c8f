"""Docstrings and type stubs: every public name is documented (numpydoc
Parameters / Returns / Raises sections that name every parameter) and stubbed
with the signature the module has."""
import ast
import inspect
import pathlib
import pydoc
import re

import pytest

import swayless
from swayless import _swayless

STUB = pathlib.Path(__file__).resolve().parents[1] / "swayless" / "_swayless.pyi"


def public_names():
    return [n for n in swayless.__all__ if not n.startswith("_")]


def test_all_matches_the_extension():
    ext = {n for n in dir(_swayless) if not n.startswith("_")}
    assert ext == set(public_names())


def test_every_public_name_has_a_docstring():
    for name in public_names():
        obj = getattr(swayless, name)
        assert obj.__doc__ and len(obj.__doc__.strip()) > 20, name
        if inspect.isclass(obj) and not hasattr(obj, "__members__"):
            for attr, member in vars(obj).items():
                if attr.startswith("_"):
                    continue
                doc = getattr(member, "__doc__", None)
                assert doc and doc.strip(), f"{name}.{attr} has no docstring"


def test_help_is_useful_and_cites_the_paper():
    text = pydoc.render_doc(swayless.design_tdf, renderer=pydoc.plaintext)
    for needle in ("wn", "zeta", "K", "eq. 6", "eq. 8", "ValueError", "A1"):
        assert needle in text, needle
    assert "eq. 21" in swayless.AlgebraicEstimator.__doc__
    assert "Algorithm 1" in swayless.Shaper.__doc__
    assert "GIL" in swayless.AlgebraicEstimator.run.__doc__
    assert "numpy.typing.ArrayLike" in swayless.AlgebraicEstimator.run.__doc__  # signature line


def test_stub_declares_every_public_name_and_parses():
    tree = ast.parse(STUB.read_text())
    declared = set()
    for node in tree.body:
        if isinstance(node, (ast.ClassDef, ast.FunctionDef)):
            declared.add(node.name)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            declared.add(node.target.id)
    missing = set(public_names()) | {"__version__"}
    assert missing - declared == set()
    assert (STUB.parent / "py.typed").exists()


# ---- numpydoc ------------------------------------------------------------------------


def sections(doc):
    """{section title: body} of a numpydoc docstring (a title underlined with dashes)."""
    lines = inspect.cleandoc(doc).splitlines()
    out, title = {}, None
    for i, line in enumerate(lines):
        nxt = lines[i + 1] if i + 1 < len(lines) else ""
        if line.strip() and re.fullmatch(r"-{3,}", nxt.strip()) and len(nxt.strip()) == len(line.strip()):
            title = line.strip()
            out[title] = []
        elif title and not re.fullmatch(r"-{3,}", line.strip()):
            out[title].append(line)
    return out


def documented_parameters(doc):
    """Names of the entries "name : type" / "a, b : type" of the Parameters section."""
    names = set()
    for line in sections(doc).get("Parameters", []):
        m = re.match(r"^([A-Za-z_][\w]*(?:, [A-Za-z_][\w]*)*) :", line)
        if m:
            names.update(m.group(1).split(", "))
    return names


def runtime_signature(obj):
    """The signature the module has: inspect.signature, or pybind11's docstring
    line for the per-sample methods that are called directly."""
    try:
        return inspect.signature(obj)
    except (ValueError, TypeError):
        return swayless._pybind11_signature(obj)


def parameters_of(sig):
    return [p for p in sig.parameters.values() if p.name != "self"]


def returns_none(obj):
    return (obj.__doc__ or "").split("\n", 1)[0].rstrip().endswith("-> None")


def public_functions():
    return [n for n in public_names() if callable(getattr(swayless, n)) and not inspect.isclass(getattr(swayless, n))]


def public_classes():
    classes = [n for n in public_names() if inspect.isclass(getattr(swayless, n))]
    return [n for n in classes if not hasattr(getattr(swayless, n), "__members__")]  # not the enums


def public_methods():
    """(qualname, method) of every public method that takes arguments."""
    out = []
    for cname in public_classes():
        cls = getattr(swayless, cname)
        for attr, member in vars(cls).items():
            if attr.startswith("_") or isinstance(member, property) or not callable(member):
                continue
            if (member.__doc__ or "").startswith("Deprecated alias"):
                continue
            sig = runtime_signature(member)
            if sig is not None and parameters_of(sig):
                out.append((f"{cname}.{attr}", member))
    return out


@pytest.mark.parametrize("name", public_functions())
def test_every_function_has_numpydoc_sections_naming_each_parameter(name):
    f = getattr(swayless, name)
    parts = sections(f.__doc__)
    params = {p.name for p in parameters_of(inspect.signature(f))}
    assert "Parameters" in parts and "Returns" in parts and "Raises" in parts, (name, sorted(parts))
    assert params - documented_parameters(f.__doc__) == set(), name
    assert documented_parameters(f.__doc__) - params == set(), name  # no stale names


@pytest.mark.parametrize("name", public_classes())
def test_every_class_documents_its_constructor(name):
    cls = getattr(swayless, name)
    if "__signature__" not in vars(cls):  # made by the library (results), no public constructor
        assert "Parameters" not in sections(cls.__doc__)
        return
    params = {p.name for p in inspect.signature(cls).parameters.values()}
    documented = documented_parameters(cls.__doc__)
    assert params == documented, name
    if params:
        assert "Raises" in sections(cls.__doc__), name


@pytest.mark.parametrize("qualname, method", public_methods(), ids=lambda v: v if isinstance(v, str) else "")
def test_every_method_with_arguments_has_numpydoc_sections(qualname, method):
    params = {p.name for p in parameters_of(runtime_signature(method))}
    parts = sections(method.__doc__)
    assert "Parameters" in parts, qualname
    assert params == documented_parameters(method.__doc__), qualname
    assert returns_none(method) or "Returns" in parts, qualname


def test_help_of_shaper_documents_all_its_parameters():
    text = pydoc.render_doc(swayless.Shaper, renderer=pydoc.plaintext)
    params = list(inspect.signature(swayless.Shaper).parameters)
    assert len(params) == 33
    for p in params:
        assert re.search(rf"^\s*\|?\s*{p} :", text, re.M), p


def test_module_docstring_quick_start_runs():
    text = swayless.__doc__
    # the indented code block after "Quick start::", up to the next unindented line
    block = re.match(r"\n\n((?:(?: {4}.*)?\n)+)", text[text.index("Quick start::") + len("Quick start::") :]).group(1)
    assert "simulate_maneuver" in block and "refine()" in block
    exec(compile(inspect.cleandoc(block), "swayless.__doc__", "exec"), {})


# ---- the stub matches the module ------------------------------------------------------------


def stub_functions():
    """(qualname, ast.FunctionDef) of every function and method the stub declares."""
    tree = ast.parse(STUB.read_text())
    out = []
    for node in tree.body:
        if isinstance(node, ast.FunctionDef) and not node.name.startswith("_"):
            out.append((node.name, node))
        elif isinstance(node, ast.ClassDef) and not node.name.startswith("_"):
            for item in node.body:
                if not isinstance(item, ast.FunctionDef):
                    continue
                decorators = {getattr(d, "id", None) for d in item.decorator_list}
                if "property" in decorators or (item.name.startswith("__") and item.name != "__init__"):
                    continue
                out.append((f"{node.name}.{item.name}", item))
    return out


def stub_parameters(fn):
    """[(name, kind, default)] of a stub def, without self."""
    a = fn.args
    P = inspect.Parameter
    positional = a.posonlyargs + a.args
    defaults = [P.empty] * (len(positional) - len(a.defaults)) + [ast.literal_eval(d) for d in a.defaults]
    out = [(arg.arg, P.POSITIONAL_OR_KEYWORD, d) for arg, d in zip(positional, defaults)]
    for arg, d in zip(a.kwonlyargs, a.kw_defaults):
        out.append((arg.arg, P.KEYWORD_ONLY, P.empty if d is None else ast.literal_eval(d)))
    return [p for p in out if p[0] != "self"]


@pytest.mark.parametrize("qualname, fn", stub_functions(), ids=lambda v: v if isinstance(v, str) else "")
def test_stub_signature_matches_the_module(qualname, fn):
    owner, _, attr = qualname.rpartition(".")
    if owner:
        cls = getattr(swayless, owner)
        obj = cls if attr == "__init__" else getattr(cls, attr, None)
    else:
        obj = getattr(swayless, attr, None)
    assert obj is not None, f"the stub declares {qualname}, the module has no such thing"
    if attr == "__init__" and "__signature__" not in vars(obj):
        return  # an inherited constructor (TrapezoidCascade: IteratedIntegrals)
    runtime = [(p.name, p.kind, p.default) for p in parameters_of(runtime_signature(obj))]
    assert stub_parameters(fn) == runtime, qualname


README = pathlib.Path(__file__).resolve().parents[2] / "README.md"


def test_readme_python_example_runs(capsys):
    """The README's 20-line Python example runs as printed, with the values it shows."""
    text = README.read_text()
    start = text.index("```python") + len("```python")
    code = text[start:text.index("```", start)]
    exec(compile(code, str(README), "exec"), {})
    out = capsys.readouterr().out.splitlines()
    assert out[0] == "[0.73521944 1.47043887 2.5        3.23521944 3.97043887] [ 60. 180. 240. 180.  60.]"
    pointwise, refined, std = (float(v) for v in out[1].split())
    assert abs(refined - 4.273) < 3 * std  # the refined estimate is within its own error bar
    assert 0.05 < std < 0.15
