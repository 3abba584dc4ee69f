"""An FMU archive checked before anything in it is unpacked or read: entries inside its folder, sane sizes.

FMUs come from vendors and colleagues; fmpy unpacks what it is given. An entry with an absolute path, a ``..``
or a symbolic link would land outside the FMU's folder, and a zip bomb would fill the disk.
"""

from __future__ import annotations

import zipfile

__all__ = ["check_archive", "MAX_DESCRIPTION_BYTES", "MAX_UNPACKED_BYTES"]

MAX_DESCRIPTION_BYTES = 20_000_000  # a model description of 100,000 variables is about 20 MB
MAX_UNPACKED_BYTES = 2_000_000_000


def check_archive(path) -> None:
    """An FMU's entries must stay inside the folder it is unpacked into, and be of a sane size: an absolute path,
    a ``..``, a symbolic link, a huge description or a zip bomb is refused (exit 2) before anything is unpacked."""
    import stat

    from ..errors import InputError

    try:
        with zipfile.ZipFile(path) as z:
            infos = z.infolist()
    except (OSError, zipfile.BadZipFile) as exc:
        raise InputError(f"not a readable zip archive ({exc})", file=str(path)) from None
    total = 0
    for info in infos:
        name = info.filename
        parts = name.replace("\\", "/").split("/")
        if name.startswith(("/", "\\")) or (len(name) > 1 and name[1] == ":") or ".." in parts:
            raise InputError(f"unsafe entry {name!r}: it would be unpacked outside the FMU's folder", file=str(path))
        if stat.S_ISLNK(info.external_attr >> 16):
            raise InputError(f"unsafe entry {name!r}: a symbolic link", file=str(path))
        if name == "modelDescription.xml" and info.file_size > MAX_DESCRIPTION_BYTES:
            raise InputError(f"modelDescription.xml is {info.file_size:,} bytes (at most {MAX_DESCRIPTION_BYTES:,})",
                             file=str(path))  # fmt: skip
        total += info.file_size
    if total > MAX_UNPACKED_BYTES:
        raise InputError(f"it unpacks to {total:,} bytes (at most {MAX_UNPACKED_BYTES:,})", file=str(path))
