"""Docstrings and type stubs: every public name is documented and stubbed."""
import ast
import inspect
import pathlib
import pydoc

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
