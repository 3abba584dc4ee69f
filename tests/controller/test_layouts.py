"""Every ctypes structure of the controller's Python binding against the C header it mirrors: the size and every
field's offset, as the C compiler lays them out (a field added, dropped or reordered on one side fails here, not
as garbage in a run)."""

import ctypes
import shutil
import subprocess

import pytest

from controller import clib
from controller.cest import EstSetup
from controller.cmpc import MpcInfo, MpcSetup
from controller.model4 import Scara4Dyn
from controller.qp import QpResult
from controller.topology import CTopology
from controller.ukf_model import ScaraDyn, UkfModel
from controller.ukf_model4 import Ukf4Model

STRUCTS = {  # the C type, its header, the ctypes mirror
    "MpcSetup": ("mpc.h", MpcSetup),
    "MpcInfo": ("mpc.h", MpcInfo),
    "QpResult": ("qp.h", QpResult),
    "EstSetup": ("est.h", EstSetup),
    "UkfModel": ("ukf_model.h", UkfModel),
    "ScaraDyn": ("scara_dyn.h", ScaraDyn),
    "Ukf4Model": ("ukf_model4.h", Ukf4Model),
    "Scara4Dyn": ("scara4_dyn.h", Scara4Dyn),
    "Topology": ("topology.h", CTopology),
}


def _c_layouts(tmp_path) -> dict[str, dict[str, int]]:
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        pytest.skip("no C compiler")
    lines = ["#include <stddef.h>", "#include <stdio.h>"]
    lines += sorted({f'#include "{h}"' for h, _ in STRUCTS.values()})
    lines.append("int main(void) {")
    for cname, (_h, py) in STRUCTS.items():
        lines.append(f'    printf("{cname} . %lu\\n", (unsigned long)sizeof({cname}));')
        for field, _t in py._fields_:
            lines.append(f'    printf("{cname} {field} %lu\\n", (unsigned long)offsetof({cname}, {field}));')
    lines.append("    return 0;\n}")
    src = tmp_path / "layouts.c"
    src.write_text("\n".join(lines) + "\n")
    exe = tmp_path / "layouts"
    subprocess.run([cc, "-std=c99", f"-I{clib.HERE}", f"-I{clib.DYNAMICS}", "-o", str(exe), str(src)], check=True,
                   capture_output=True)  # fmt: skip
    out: dict[str, dict[str, int]] = {}
    for line in subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout.splitlines():
        name, field, value = line.split()
        out.setdefault(name, {})[field] = int(value)
    return out


def test_every_ctypes_structure_matches_its_c_header(tmp_path):
    c = _c_layouts(tmp_path)
    for cname, (_h, py) in STRUCTS.items():
        assert ctypes.sizeof(py) == c[cname]["."], cname
        for field, _t in py._fields_:
            assert getattr(py, field).offset == c[cname][field], f"{cname}.{field}"
