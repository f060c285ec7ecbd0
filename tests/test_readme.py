"""The README's examples print what its comments say (the pose estimator's block), and
the prose figures quoted from that block are the block's own.

Each block runs in a fresh interpreter, as a reader runs it. (The dead-taxel fill
weights are no longer cached per process, 8899896: each estimator keeps its own store,
``fills=``, so what ran before in a process no longer changes a block's last digit.)
"""

import os
import re
import subprocess
import sys

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
README = os.path.join(os.path.dirname(HERE), "README.md")


def _blocks() -> list[str]:
    with open(README, encoding="utf-8") as f:
        return re.findall(r"```python\n(.*?)```", f.read(), re.S)


def _pose_block() -> str:
    (block,) = [b for b in _blocks() if "PinchEstimator(" in b]
    return block


def _run(source: str, tmp_path) -> list[str]:
    script = tmp_path / "block.py"
    script.write_text(source, encoding="utf-8")
    proc = subprocess.run(
        [sys.executable, str(script)], capture_output=True, text=True, timeout=600
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    return proc.stdout.splitlines()


@pytest.mark.slow
def test_pose_estimator_block_prints_its_comment(tmp_path):
    block = _pose_block()
    expected = re.search(r"\nprint\(.*\n# (.*)\n", block).group(1)
    assert _run(block, tmp_path)[-1] == expected


@pytest.mark.slow
def test_pose_block_without_grip_reference_is_the_prose_figure(tmp_path):
    # "... so after 30 steps (60 pad frames) the offset read X ± S mm ..., not yet
    # trusted": the same block with est.set_grip_reference(...) left out
    block = _pose_block()
    start = block.index("est.set_grip_reference(")
    block = block[:start] + block[block.index("for j in range(30)") :]
    tilt, offset, std, trusted, *_ = _run(block, tmp_path)[-1].split()
    with open(README, encoding="utf-8") as f:
        text = " ".join(f.read().split())
    m = re.search(r"\(60 pad frames\) the offset read (-?\d+\.\d) ± (\d+\.\d) mm", text)
    assert m, "the README's grip-reference prose"
    assert f"{float(offset) * 1e3:.1f}" == m.group(1)
    assert f"{float(std) * 1e3:.1f}" == m.group(2)
    assert trusted == "False"
