"""Shared fixtures of the Python module's tests: where the sources and the CLI are, and a way
to run the CLI for comparisons."""
import json
import os
import pathlib
import subprocess

import pytest

SOURCE = pathlib.Path(os.environ.get("FCGRASP_SOURCE", pathlib.Path(__file__).parents[2]))
BIN = os.environ.get("FCGRASP_BIN", str(SOURCE / "build" / "bin" / "fcgrasp"))


@pytest.fixture
def source_dir():
    return SOURCE


def cli(*args, cwd=None):
    """Runs the fcgrasp binary; returns the CompletedProcess (never raises on exit codes)."""
    return subprocess.run([BIN, *map(str, args)], capture_output=True, text=True, cwd=cwd)


@pytest.fixture
def run_cli():
    return cli


@pytest.fixture
def torus_pcd(tmp_path_factory):
    """A 300-point torus with inward normals, written by `fcgrasp sample`."""
    path = tmp_path_factory.mktemp("torus") / "torus.pcd"
    r = cli("sample", "torus", "-o", path, "--count", 300)
    assert r.returncode == 0, r.stderr
    return path


# Fields of a grasps.json that depend on the clock, the run or the machine, not the input.
VOLATILE = {"first_grasp_s", "search_s", "verify_s", "rank_s", "total_s", "refine_s",
            "tests_per_s", "run_id", "provenance", "seconds", "total_seconds"}


def strip_volatile(doc):
    if isinstance(doc, dict):
        return {k: strip_volatile(v) for k, v in doc.items() if k not in VOLATILE}
    if isinstance(doc, list):
        return [strip_volatile(v) for v in doc]
    return doc


def load_json(path):
    with open(path, encoding="utf-8") as f:
        return json.load(f)
