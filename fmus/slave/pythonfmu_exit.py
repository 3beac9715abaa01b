"""Work around a use-after-free in pythonfmu 0.7's binary at process exit.

The binary keeps a static ``std::shared_ptr<PyState>`` (``(anonymous namespace)::pyState``). At
exit the C++ runtime destroys it (freeing the PyState), and afterwards the library's destructor
(``finalizePythonInterpreter``) resets the same, already destroyed, shared_ptr: it decrements a
count inside the freed block, which corrupts malloc's free lists ("corrupted double-linked
list", found with valgrind) once enough FMU binaries are loaded. The binary cannot be unloaded
earlier (C++ unique symbols), so every process that loaded one is exposed.

``disarm_at_exit(binary)`` registers a Python atexit handler (it runs before the C++ exit
handlers) that zeroes that static shared_ptr in the loaded copy of ``binary``: both exit paths
then see an empty pointer, and the PyState (whose thread has already ended when Python was
running first) is left allocated. Linux x86-64 ELF only; anything unexpected and it does nothing.
"""
import atexit
import ctypes
import struct
from pathlib import Path

SYMBOL = b"_ZN12_GLOBAL__N_17pyStateE"
_PENDING = {}          # resolved binary path -> offset of the symbol
_registered = []


def symbol_offset(elf: bytes, name: bytes):
    """st_value of symbol ``name`` in the .symtab of a 64-bit little-endian ELF, or None."""
    if elf[:4] != b"\x7fELF" or elf[4] != 2 or elf[5] != 1:
        return None
    (shoff,) = struct.unpack_from("<Q", elf, 0x28)
    shentsize, shnum = struct.unpack_from("<HH", elf, 0x3A)
    for i in range(shnum):
        sh = shoff + i * shentsize
        (sh_type,) = struct.unpack_from("<I", elf, sh + 4)
        if sh_type != 2:   # SHT_SYMTAB
            continue
        offset, size = struct.unpack_from("<QQ", elf, sh + 0x18)
        (link,) = struct.unpack_from("<I", elf, sh + 0x28)
        (entsize,) = struct.unpack_from("<Q", elf, sh + 0x38)
        (strtab,) = struct.unpack_from("<Q", elf, shoff + link * shentsize + 0x18)
        for k in range(size // entsize):
            st = offset + k * entsize
            (st_name,) = struct.unpack_from("<I", elf, st)
            start = strtab + st_name
            if elf[start:start + len(name) + 1] == name + b"\0":
                return struct.unpack_from("<Q", elf, st + 8)[0]
    return None


def _load_base(path: str):
    """Start of the mapping of ``path`` at file offset 0 in this process, or None."""
    try:
        lines = Path("/proc/self/maps").read_text().splitlines()
    except OSError:
        return None
    for line in lines:
        parts = line.split(None, 5)
        if len(parts) == 6 and int(parts[2], 16) == 0 and parts[5].split(" (deleted)")[0] == path:
            return int(parts[0].split("-")[0], 16)
    return None


def _disarm():
    for path, offset in list(_PENDING.items()):
        base = _load_base(path)
        if base is not None:
            ctypes.memset(base + offset, 0, 16)   # {pointer, control block} of the shared_ptr


def disarm_at_exit(binary) -> None:
    """Register the loaded pythonfmu binary ``binary`` (a path) to be disarmed at exit."""
    try:
        path = str(Path(binary).resolve())
        if path in _PENDING:
            return
        data = Path(path).read_bytes()
        offset = symbol_offset(data, SYMBOL)
        if offset is None or not data.startswith(b"\x7fELF"):
            return
        _PENDING[path] = offset
        if not _registered:
            atexit.register(_disarm)
            _registered.append(True)
    except Exception:
        pass   # a workaround must never break the FMU
