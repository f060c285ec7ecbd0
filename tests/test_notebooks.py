"""The teaching notebooks run top to bottom (nbclient), with outputs stripped in git."""

import glob
import os
import re

import nbformat
import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
NB_DIR = os.path.join(os.path.dirname(HERE), "notebooks")
NOTEBOOKS = sorted(glob.glob(os.path.join(NB_DIR, "[0-9]*.ipynb")))


def test_four_notebooks_exist():
    names = [os.path.basename(p)[:2] for p in NOTEBOOKS]
    assert names == ["01", "02", "03", "04"], names


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[os.path.basename(p) for p in NOTEBOOKS])
def test_outputs_are_stripped(path):
    nb = nbformat.read(path, as_version=4)
    for cell in nb.cells:
        if cell.cell_type == "code":
            assert not cell.outputs and cell.execution_count is None, path


@pytest.mark.xdist_group("kernels")
@pytest.mark.parametrize("path", NOTEBOOKS, ids=[os.path.basename(p) for p in NOTEBOOKS])
def test_notebook_executes(path, tmp_path):
    from jupyter_client import KernelManager
    from nbclient import NotebookClient

    nb = nbformat.read(path, as_version=4)
    # IPC sockets, not TCP: no port races with other tests (meshcat server, kernels)
    km = KernelManager(kernel_name="python3", transport="ipc", ip=str(tmp_path / "kernel"))
    env_backend = os.environ.get("MPLBACKEND")
    os.environ["MPLBACKEND"] = "Agg"
    try:
        NotebookClient(
            nb,
            km=km,
            timeout=240,
            kernel_name="python3",
            resources={"metadata": {"path": str(tmp_path)}},
        ).execute()
    finally:
        if env_backend is None:
            os.environ.pop("MPLBACKEND", None)
        else:
            os.environ["MPLBACKEND"] = env_backend
    errors = [
        o for c in nb.cells if c.cell_type == "code" for o in c.outputs if o.output_type == "error"
    ]
    assert not errors
    if os.path.basename(path).startswith("04"):
        _check_estimate_against_truth(nb)


def _check_estimate_against_truth(nb):
    """Notebook 04 prints the COG estimate beside the truth: both along the tool's +x,
    so they must agree in sign and to within a few standard errors (the estimate's own
    axis has a sign the frames do not fix; printed raw, -25 mm read against +25 mm)."""
    text = "".join(o.get("text", "") for c in nb.cells if c.cell_type == "code" for o in c.outputs)
    found = re.search(r"estimated offset ([-+][\d.]+) ± ([\d.]+) mm, true ([-+][\d.]+) mm", text)
    assert found, text
    est, std, true = (float(g) for g in found.groups())
    assert abs(true) > 20.0
    assert abs(est - true) <= 4.0 * std, (est, std, true)
    for true, est in re.findall(r"true offset ([-+][\d.]+) mm, estimated ([-+][\d.]+) mm", text):
        assert abs(float(est) - float(true)) <= 2.0, (true, est)
