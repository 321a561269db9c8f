#!/usr/bin/env python3
"""Execute every notebook of examples/python/ (the ctest example_notebooks).

    python3 examples/python/run_notebooks.py [--outdir DIR] [--timeout S] [NOTEBOOK ...]

Each notebook runs top to bottom in a fresh kernel (nbclient, ipykernel) whose
interpreter is this one (sys.executable: the one with numpy and, via PYTHONPATH,
swayless), with the notebook's directory as the working directory. A notebook
fails if a cell raises (its asserts are the test) or takes longer than --timeout
seconds, and also if the committed file holds outputs or execution counts:
notebooks are committed clean (clear them in Jupyter, or run
`python3 examples/python/run_notebooks.py --strip NOTEBOOK`).

--outdir DIR writes the executed copies (with outputs and figures) there, e.g.
build/notebooks, to look at. Exit status: 0 all passed, 1 a notebook failed,
77 nbclient/nbformat/ipykernel are missing (ctest reports the test as skipped).
"""

import argparse
import json
import os
import pathlib
import shutil
import sys
import tempfile
import time

HERE = pathlib.Path(__file__).resolve().parent
SKIP = 77  # ctest SKIP_RETURN_CODE
# ipykernel's debugger (debugpy) warns about frozen modules at every start; the kernel inherits this
os.environ.setdefault("PYDEVD_DISABLE_FILE_VALIDATION", "1")

try:
    import nbformat
    from nbclient import NotebookClient
    from nbclient.exceptions import CellExecutionError, CellTimeoutError
    from ipykernel.kernelspec import write_kernel_spec
except ImportError as e:  # the Debian packages python3-nbclient python3-ipykernel python3-nbformat
    print("run_notebooks: skipped, %s (install python3-nbclient python3-ipykernel python3-nbformat)" % e)
    sys.exit(SKIP)


def committed_outputs(nb):
    """What a committed notebook must not hold: outputs and execution counts (empty if clean)."""
    code = [(i, c) for i, c in enumerate(nb.cells) if c.cell_type == "code"]
    with_outputs = [i for i, c in code if c.get("outputs")]
    counted = [i for i, c in code if c.get("execution_count") is not None]
    found = []
    if with_outputs:
        found.append("outputs in cells %s" % with_outputs)
    if counted:
        found.append("execution counts in cells %s" % counted)
    return found


def strip(path):
    nb = nbformat.read(str(path), as_version=4)
    for cell in nb.cells:
        if cell.cell_type == "code":
            cell.outputs, cell.execution_count = [], None
    nbformat.write(nb, str(path))


def kernel_for_this_interpreter(root):
    """A 'python3' kernelspec under root/kernels that runs sys.executable; JUPYTER_PATH puts it first."""
    spec_dir = write_kernel_spec(path=os.path.join(root, "kernels", "python3"))
    os.environ["JUPYTER_PATH"] = os.pathsep.join(filter(None, [root, os.environ.get("JUPYTER_PATH")]))
    with open(os.path.join(spec_dir, "kernel.json")) as f:
        return json.load(f)["argv"]


def run(path, timeout, outdir):
    nb = nbformat.read(str(path), as_version=4)
    nbformat.validate(nb)
    problems = committed_outputs(nb)
    if problems:
        print("FAIL %s: committed with outputs (%s); clear them (--strip)" % (path.name, "; ".join(problems)))
        return False
    client = NotebookClient(nb, timeout=timeout, kernel_name="python3", allow_errors=False,
                            extra_arguments=["--InteractiveShell.colors=NoColor"],  # plain tracebacks in logs
                            resources={"metadata": {"path": str(path.parent)}})
    start = time.monotonic()
    ok = True
    try:
        client.execute()
    except (CellExecutionError, CellTimeoutError) as e:
        print("FAIL %s:\n%s" % (path.name, e))
        ok = False
    elapsed = time.monotonic() - start
    if outdir is not None:
        outdir.mkdir(parents=True, exist_ok=True)
        nbformat.write(nb, str(outdir / path.name))
    if ok:
        cells = sum(1 for c in nb.cells if c.cell_type == "code")
        print("ok   %s: %d code cells in %.1f s" % (path.name, cells, elapsed))
        for cell in nb.cells:  # the notebook's printed numbers, for the test log
            for out in cell.get("outputs", []):
                if out.get("output_type") == "stream" and out.get("name") == "stdout":
                    sys.stdout.write("     | " + out.text.rstrip("\n").replace("\n", "\n     | ") + "\n")
    return ok


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("notebooks", nargs="*", type=pathlib.Path, help="default: examples/python/*.ipynb")
    ap.add_argument("--outdir", type=pathlib.Path, help="write the executed notebooks here")
    ap.add_argument("--timeout", type=int, default=120, help="seconds per cell (default 120)")
    ap.add_argument("--strip", action="store_true", help="remove outputs and execution counts in place, run nothing")
    args = ap.parse_args()
    notebooks = [p.resolve() for p in args.notebooks] or sorted(HERE.glob("*.ipynb"))
    if not notebooks:
        print("run_notebooks: no notebooks in %s" % HERE)
        return 1
    if args.strip:
        for p in notebooks:
            strip(p)
            print("stripped %s" % p)
        return 0
    root = tempfile.mkdtemp(prefix="swayless_kernel_")
    try:
        argv = kernel_for_this_interpreter(root)
        print("kernel: %s" % " ".join(argv))
        results = [run(p, args.timeout, args.outdir) for p in notebooks]
    finally:
        shutil.rmtree(root, ignore_errors=True)
    if args.outdir is not None:
        print("executed copies in %s" % args.outdir)
    failed = results.count(False)
    print("%d of %d notebooks passed" % (len(results) - failed, len(results)))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
