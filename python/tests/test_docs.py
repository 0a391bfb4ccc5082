"""The Python examples of README.md and docs/python.md run as written."""

from __future__ import annotations

import re

from conftest import ROOT


def python_blocks(path):
    return re.findall(r"```python\n(.*?)```", (ROOT / path).read_text(), re.S)


def test_the_readme_example_maps_a_region_in_process(capsys):
    (block,) = [b for b in python_blocks("README.md") if "grasplab.region(spec)" in b]
    scope: dict = {}
    exec(compile(block, "README.md", "exec"), scope)
    r = scope["r"]
    assert scope["grasped"].sum() == r.permissible > 0 and r.ra_covered
    assert capsys.readouterr().out.split()[0] == str(r.permissible)


def test_the_bench_loop_of_docs_python_md_finds_the_optimum(server, capsys):
    base, token = server
    (block,) = [b for b in python_blocks("docs/python.md") if "def run_on_robot" in b]
    scope: dict = {"token": token}
    exec(compile(block.replace("http://127.0.0.1:8080", base), "docs/python.md", "exec"), scope)
    # The stub robot answers as the simulator does, so the bench search ends at the simulated optimum.
    assert "'l_dot': -0.003" in capsys.readouterr().out
