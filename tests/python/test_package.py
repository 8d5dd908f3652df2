"""The package as a user meets it: the typing stub is current, the example runs, the docs
hold."""
import inspect
import os
import subprocess
import sys

import fcgrasp
from conftest import SOURCE


def test_stub_is_generated_from_the_module():
    got = subprocess.run([sys.executable, str(SOURCE / "scripts" / "make_python_stub.py")],
                         capture_output=True, text=True, check=True).stdout
    assert got == (SOURCE / "python" / "fcgrasp" / "__init__.pyi").read_text(), (
        "the stub is stale: PYTHONPATH=build/python python3 scripts/make_python_stub.py "
        "> python/fcgrasp/__init__.pyi")


def test_grasp_keywords_are_the_config_keys_with_their_defaults():
    sig = inspect.signature(fcgrasp.grasp)
    keys = [p for p in sig.parameters.values() if p.kind == p.KEYWORD_ONLY]
    named = {p.name: p.default for p in keys if p.name not in ("fields", "progress", "mu", "hand")}
    assert named == fcgrasp.GRASP_DEFAULTS
    # The documented defaults of the example and of README's grasp: table.
    assert (named["half_angle_deg"], named["depth"], named["subdivision"],
            named["samples_per_cell"]) == (10.0, 4, 10, 8)
    assert named["time_budget_s"] == "auto" and named["refine"] is True


def test_public_functions_have_docstrings():
    for name in fcgrasp.__all__:
        obj = getattr(fcgrasp, name)
        if callable(obj):
            assert obj.__doc__ and len(obj.__doc__) > 20, name


def test_example_plots_a_grasp(tmp_path):
    out = tmp_path / "duck.png"
    r = subprocess.run([sys.executable, str(SOURCE / "examples" / "grasp_sample.py"),
                        "--out", str(out)], capture_output=True, text=True,
                       env=dict(os.environ, MPLBACKEND="Agg"))
    assert r.returncode == 0, r.stderr
    assert out.stat().st_size > 10000
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "best epsilon" in r.stdout
