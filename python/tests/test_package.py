"""The package as a user meets it: the README's Python, the stubs, help()."""

import ast
import inspect
import os
import re
import subprocess
from pathlib import Path

import mjcontrol
from mjcontrol import _core

from conftest import mjcontrol_binary

PYTHON = Path(__file__).resolve().parents[1]
README = PYTHON.parent / "README.md"


def test_the_readmes_python_runs(tmp_path, monkeypatch, capsys):
    """Every Python block of the README runs; one that reads what the shell
    block before it wrote (the dataset example) runs after that block, with
    the command on the PATH, and prints what its comments say."""
    blocks = re.findall(r"```(\w*)\n(.*?)```", README.read_text(), re.S)
    assert any(kind == "python" for kind, _ in blocks)
    monkeypatch.chdir(tmp_path)
    (tmp_path / "assets").symlink_to(README.parent / "assets")
    examples = 0
    for (before, shell), (kind, block) in zip([("", "")] + blocks, blocks):
        if kind != "python":
            continue
        example = before == "sh" and "mjcontrol rollout" in shell
        if example:
            path = f"{Path(mjcontrol_binary()).parent}:{os.environ['PATH']}"
            subprocess.run(["bash", "-euo", "pipefail", "-c", shell], check=True,
                           env=dict(os.environ, PATH=path), stdout=subprocess.DEVNULL)
        capsys.readouterr()
        exec(compile(block, "README.md", "exec"), {})
        if example:
            examples += 1
            said = [line.split("#")[-1].strip() for line in block.splitlines()
                    if line.strip().startswith("print(")]
            assert capsys.readouterr().out.splitlines() == said
    assert examples == 1


def test_the_stubs_name_what_the_module_has():
    tree = ast.parse((PYTHON / "mjcontrol" / "_core.pyi").read_text())
    stubbed = {}
    for node in tree.body:
        if isinstance(node, ast.ClassDef):
            members = {n.name for n in node.body if isinstance(n, ast.FunctionDef)}
            members |= {n.target.id for n in node.body if isinstance(n, ast.AnnAssign)}
            stubbed[node.name] = members
        elif isinstance(node, ast.FunctionDef):
            stubbed[node.name] = None
        elif isinstance(node, ast.AnnAssign):
            stubbed[node.target.id] = None
    public = {name for name in dir(_core) if not name.startswith("_")}
    assert public == set(stubbed)
    for name, members in stubbed.items():
        value = getattr(_core, name)
        if not inspect.isclass(value) or issubclass(value, BaseException):
            continue
        have = {m for m in dir(value) if not m.startswith("_")}
        assert have == members - {"__init__"}, name


def test_help_explains():
    for item in (mjcontrol.MjSim.step, mjcontrol.MjSim.render, mjcontrol.ControlLoop.policy_step,
                 mjcontrol.VectorEnv, mjcontrol.VectorEnv.step, mjcontrol.Env, mjcontrol.asset):
        assert item.__doc__ and len(item.__doc__) > 30, item
    assert "robosuite" in mjcontrol.__doc__
