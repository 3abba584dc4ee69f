"""The FMU binary compiled directly: the build fmpy's CMake project would do, command for command."""

from __future__ import annotations

import json
import shlex
import shutil
import subprocess
import zipfile

import pytest

from fmu_plant.build import C_FLAGS, build_fmu
from fmu_plant.compile import compile_binary, compile_commands


def _unpack(fmu, dest):
    with zipfile.ZipFile(fmu) as z:
        z.extractall(dest)
    shutil.rmtree(dest / "binaries", ignore_errors=True)
    return dest


def _flags(cmd: list[str]) -> tuple[list[str], str]:
    """A compile command's flags in order, without the compiler, its output and its source; and the source."""
    out, skip = [], False
    src = cmd[-1]
    for a in cmd[1:-1]:
        if skip:
            skip = False
            continue
        if a in ("-o", "-c"):
            skip = a == "-o"
            continue
        out.append(a)
    return out, src


@pytest.mark.parametrize(("fmi", "model"), [(2, "scara"), (3, "scara4")])
def test_the_commands_are_cmakes(tmp_path, fmi, model):
    """Each source compiled with exactly the flags, in the order, fmpy's CMake project (Release, all warnings)
    gives it, on the same sources: read from CMake's own compile_commands.json. Skipped without cmake."""
    if shutil.which("cmake") is None:
        pytest.skip("cmake is not installed: nothing to compare with")
    from fmpy.build import create_cmake_settings

    root = _unpack(build_fmu(fmi=fmi, model=model), tmp_path / "fmu")
    build = tmp_path / "build"
    build.mkdir()
    create_cmake_settings(root, build, all_warnings=True, cmake_options={"CMAKE_C_FLAGS:STRING": C_FLAGS,
                          "CMAKE_EXPORT_COMPILE_COMMANDS:BOOL": "ON"})  # fmt: skip
    import fmpy

    src_dir = str(fmpy.__path__[0]) + "/c-code"
    subprocess.run(["cmake", "-S", src_dir, "-B", str(build)], check=True, capture_output=True)
    theirs = {}
    for entry in json.loads((build / "compile_commands.json").read_text()):
        flags, src = _flags(shlex.split(entry["command"]))
        theirs[src] = flags
    compiles, _link, _target = compile_commands(root, C_FLAGS.split())
    ours = {}
    for _src, _obj, cmd in compiles:
        flags, src = _flags(cmd)
        ours[src] = flags
    assert set(ours) == set(theirs) and len(ours) >= 2
    for src in ours:
        assert ours[src] == theirs[src], src


def test_a_compile_error_names_the_command_and_keeps_the_output(tmp_path):
    """A source that does not compile raises with the failing command; the compiler's message is in the log."""
    root = _unpack(build_fmu(fmi=2, model="scara"), tmp_path / "fmu")
    (root / "sources" / "instance.c").write_text("int broken( {\n")
    log = tmp_path / "log.txt"
    with open(log, "w") as fh, pytest.raises(subprocess.CalledProcessError) as err:
        compile_binary(root, C_FLAGS.split(), fh)
    assert "instance.c" in " ".join(err.value.cmd) and "error" in log.read_text()
