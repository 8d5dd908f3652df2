"""The module is as strict as the CLI: every file-content case of the bad-input corpus, fed
through the Python loaders and run(), raises with the CLI's message (exit 2 -> ValueError, or
FileNotFoundError for a missing file) and never crashes; nothing is written."""
import os

import pytest

import fcgrasp
from conftest import SOURCE, cli

CORPUS = SOURCE / "tests" / "bad_inputs"


def cases():
    out = []
    for line in (CORPUS / "cases.txt").read_text().splitlines():
        if not line.strip() or line.startswith("#"):
            continue
        name, command, file, text = (f.strip() for f in line.split("|"))
        out.append(pytest.param(name, command, file, text, id=name))
    return out


def call(command, out_dir):
    words = command.replace("{dir}", str(CORPUS)).replace("{out}", str(out_dir)).split()
    verb, path = words[0], words[1]
    if verb == "grasp":
        return lambda: fcgrasp.grasp(fcgrasp.load_points(path), depth=2)
    if verb == "run":
        return lambda: fcgrasp.run(path, output_dir=out_dir / "run")
    if verb == "verify":
        return lambda: fcgrasp.verify(path)
    raise AssertionError(f"no Python form for {verb}")


@pytest.mark.parametrize("name,command,file,text", cases())
def test_bad_input_raises_the_cli_message(name, command, file, text, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    with pytest.raises((ValueError, FileNotFoundError)) as e:
        call(command, out)()
    message = str(e.value)
    assert text in message and file in message
    # The same line as the command line's, without its "fcgrasp: error: " prefix.
    cli_out = tmp_path / "cli"
    cli_out.mkdir()
    r = cli(*command.replace("{dir}", str(CORPUS)).replace("{out}", str(cli_out)).split())
    assert r.returncode == 2
    assert r.stderr.strip().splitlines()[-1] == "fcgrasp: error: " + message
    missing = "file not found" in message or "no such file" in message.lower()
    assert isinstance(e.value, FileNotFoundError) == missing
    assert os.listdir(out) == []  # nothing half-written


def test_missing_files_raise_file_not_found(tmp_path):
    for f in (lambda: fcgrasp.load_points(tmp_path / "nope.pcd"),
              lambda: fcgrasp.load_scan(tmp_path / "nope.pcd"),
              lambda: fcgrasp.load_mesh(tmp_path / "nope.ply"),
              lambda: fcgrasp.run(tmp_path / "nope.yaml"),
              lambda: fcgrasp.verify(tmp_path / "nope.json")):
        with pytest.raises(FileNotFoundError, match="nope"):
            f()


def test_bad_configs_raise_value_error_naming_the_key():
    with pytest.raises(ValueError, match="grasp.depth"):
        fcgrasp.run({"source": {"type": "torus"}, "grasp": {"depth": -1}})
    with pytest.raises(ValueError, match="unknown key"):
        fcgrasp.run({"source": {"type": "torus"}, "grasp": {"deepth": 3}})
    with pytest.raises(ValueError, match="stages"):
        fcgrasp.run({"source": {"type": "torus"}, "stages": [{"no_such_stage": {}}]})
    with pytest.raises(ValueError, match="not a number"):
        fcgrasp.run({"source": {"type": "torus"}, "grasp": {"depth": object()}})
    with pytest.raises(ValueError, match="not a fcgrasp.grasps/1 file"):
        fcgrasp.verify({"format": "something else"})
    with pytest.raises(ValueError, match="--cone-edges"):
        fcgrasp.verify({"format": "fcgrasp.grasps/1", "grasps": []}, cone_edges=8)
