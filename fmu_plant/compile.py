"""Compile an unpacked source FMU into its platform binary with the C compiler, one process per source file.

This is the build fmpy's CMake project (``fmpy.build.build_platform_binary``, configuration Release, all
warnings) does, with the same settings read from the same model description: its source files, preprocessor
definitions and language standard, the FMI headers fmpy ships, the model identifier as the library's name,
``binaries/<platform>/``. The compiler commands are CMake's for that project, flag for flag and in its order
(``-D<model>_EXPORTS``, the caller's flags, ``-O3 -DNDEBUG``, the standard, ``-fPIC``, ``-Wall -Wextra
-Wpedantic``; tested against CMake's own ``compile_commands.json``). Without CMake's configure step (it
detects the compiler anew each time, about a second) a plant FMU builds in a third of the time, and CMake is
not needed at all.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

__all__ = ["compile_binary", "compile_commands", "compiler", "run_parallel"]

# CMake's CMAKE_C_FLAGS_RELEASE for GCC and Clang, and what fmpy's CMakeLists adds with all warnings
RELEASE = ("-O3", "-DNDEBUG")
WARNINGS = ("-Wall", "-Wextra", "-Wpedantic")
# a language standard as CMake asks GCC and Clang for it (CMAKE_C_STANDARD, extensions on by default)
STANDARDS = {"C89": "-std=gnu90", "C90": "-std=gnu90", "C99": "-std=gnu99", "C11": "-std=gnu11", "C17": "-std=gnu17"}


def compiler() -> str | None:
    """The C compiler: ``$CC`` as given (a wrong one fails when run, naming it), else the first of cc, gcc,
    clang on the path (None: there is none). The controller's C library is built with the same one."""
    cc = os.environ.get("CC")
    if cc:
        return cc
    return next((shutil.which(c) for c in ("cc", "gcc", "clang") if shutil.which(c)), None)


def compile_commands(root: Path, c_flags: list[str], libs: tuple[str, ...] = ("-lm",)):
    """``(compiles, link, target)``: one ``(source, object, command)`` per source file of ``root``'s model
    description, the link command and the library it writes (objects in ``root``'s parent folder)."""
    import fmpy
    from fmpy import read_model_description

    cc = compiler()
    if cc is None:
        raise OSError("no C compiler found: install one (apt-get install gcc)")
    md = read_model_description(str(root))
    files = md.buildConfigurations[0].sourceFileSets[0]
    ident = (md.coSimulation or md.modelExchange).modelIdentifier
    std = [STANDARDS[files.language]] if files.language in STANDARDS else []
    # CMake defines <target>_EXPORTS in every source of a shared library, before the model's own definitions
    defs = [f"-D{ident}_EXPORTS", *(f"-D{d.name}={d.value}" for d in files.preprocessorDefinitions)]
    include = [f"-I{Path(fmpy.__file__).parent / 'c-code'}", f"-I{root / 'sources'}"]
    flags = [*defs, *include, *c_flags, *RELEASE, *std, "-fPIC", *WARNINGS]
    platform = fmpy.platform if md.fmiVersion == "2.0" else fmpy.platform_tuple
    target = root / "binaries" / platform / f"{ident}{fmpy.sharedLibraryExtension}"
    objs = root.parent / "objects"
    compiles = []
    for name in files.sourceFiles:
        src, obj = root / "sources" / name, objs / (Path(name).stem + ".o")
        compiles.append((src, obj, [cc, *flags, "-c", "-o", str(obj), str(src)]))
    soname = [f"-Wl,-soname,{target.name}"] if sys.platform.startswith("linux") else []
    link = [cc, "-fPIC", *c_flags, *RELEASE, "-shared", *soname, "-o", str(target),
            *(str(o) for _s, o, _c in compiles), *libs]  # fmt: skip
    return compiles, link, target


def compile_binary(root: Path, c_flags: list[str], log, libs: tuple[str, ...] = ("-lm",)) -> Path:
    """Build ``root``'s binary (an unpacked FMU with ``modelDescription.xml`` and ``sources/``).

    ``c_flags`` go before the release flags (as ``CMAKE_C_FLAGS`` does); ``log`` (a text file) receives each
    command and the compiler's output. Raises ``subprocess.CalledProcessError`` naming the first failing
    command, with its output in the log. Returns the library written.
    """
    compiles, link, target = compile_commands(root, c_flags, libs)
    target.parent.mkdir(parents=True, exist_ok=True)
    compiles[0][1].parent.mkdir(parents=True, exist_ok=True)
    for stage in ([cmd for _src, _obj, cmd in compiles], [link]):
        failed = None
        for cmd, code, out in run_parallel(stage):
            log.write(" ".join(cmd) + "\n" + out)
            if code != 0 and failed is None:
                failed = subprocess.CalledProcessError(code, cmd)
        if failed is not None:
            raise failed
    return target


def run_parallel(commands: list[list[str]]) -> list[tuple[list[str], int, str]]:
    """Every command in a process of its own, all at once (a compiler per source file); ``(command, return
    code, output)`` of each, in order, standard error in the output."""
    jobs = [(cmd, subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True))
            for cmd in commands]  # fmt: skip
    done = []
    for cmd, job in jobs:
        out, _ = job.communicate()
        done.append((cmd, job.returncode, out))
    return done
