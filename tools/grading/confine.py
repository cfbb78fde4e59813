"""What a submission's process may do, set by the process on itself before it runs any student code.

Everything here runs in the child (:mod:`grading.child`), after its imports and before the first cell:

* :func:`set_limits` - CPU time and address space (``resource.setrlimit``), no core files;
* :func:`drop_root` - when the grader runs as root, the child becomes ``nobody`` (it cannot then signal
  the grader or write a file of root's);
* :func:`landlock` - Linux Landlock (kernel 5.13 on, unprivileged): the child may read only the folders
  it needs (Python, the ``twolink`` package, system libraries) and write only its own working folder;
  no TCP (ABI 4 on) and no signals to processes outside the sandbox (ABI 6 on). The repository, the
  hidden tests and the grade sheet are out of its reach;
* :func:`no_processes` - a seccomp filter: no ``fork``, ``execve`` or non-thread ``clone``, and ``kill``
  only of itself, so a submission cannot start a program or leave a process behind.

Each returns a short description of what it did ("landlock ABI 7", "seccomp: unavailable ..."), which the
grader prints once per run. A layer the kernel does not offer is reported, not faked.
"""

from __future__ import annotations

import ctypes
import os
import platform
import resource
import struct

_libc = ctypes.CDLL(None, use_errno=True)
_libc.syscall.restype = ctypes.c_long
_libc.prctl.argtypes = [ctypes.c_int, ctypes.c_ulong, ctypes.c_ulong, ctypes.c_ulong, ctypes.c_ulong]
PR_SET_NO_NEW_PRIVS, PR_SET_SECCOMP, SECCOMP_MODE_FILTER = 38, 22, 2
NOBODY = 65534

# Landlock (include/uapi/linux/landlock.h); the syscall numbers are the same on x86_64 and aarch64
SYS_CREATE_RULESET, SYS_ADD_RULE, SYS_RESTRICT_SELF = 444, 445, 446
FS_EXECUTE, FS_WRITE_FILE, FS_READ_FILE, FS_READ_DIR = 1 << 0, 1 << 1, 1 << 2, 1 << 3
FS_ALL_V1 = (1 << 13) - 1  # execute .. make_sym
FS_REFER, FS_TRUNCATE, FS_IOCTL_DEV = 1 << 13, 1 << 14, 1 << 15
FILE_ONLY = FS_EXECUTE | FS_WRITE_FILE | FS_READ_FILE | FS_TRUNCATE | FS_IOCTL_DEV
NET_BIND_TCP, NET_CONNECT_TCP = 1 << 0, 1 << 1
SCOPE_ABSTRACT_UNIX_SOCKET, SCOPE_SIGNAL = 1 << 0, 1 << 1
READ = FS_EXECUTE | FS_READ_FILE | FS_READ_DIR


class _PathBeneath(ctypes.Structure):
    _pack_ = 1
    _fields_ = [("allowed_access", ctypes.c_uint64), ("parent_fd", ctypes.c_int32)]


def _handled_fs(abi: int) -> int:
    fs = FS_ALL_V1
    fs |= FS_REFER if abi >= 2 else 0
    fs |= FS_TRUNCATE if abi >= 3 else 0
    return fs | (FS_IOCTL_DEV if abi >= 5 else 0)


def set_limits(cpu_seconds: int, memory_mb: int) -> str:
    """CPU seconds (SIGXCPU, then SIGKILL a second later) and address space (``MemoryError``) of the child."""
    resource.setrlimit(resource.RLIMIT_CPU, (cpu_seconds, cpu_seconds + 1))
    resource.setrlimit(resource.RLIMIT_AS, (memory_mb << 20, memory_mb << 20))
    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
    return f"limits: {cpu_seconds} s CPU, {memory_mb} MB address space"


def drop_root(wanted: bool) -> str:
    """Become ``nobody`` if running as root and ``wanted`` (Python and the package are readable by others)."""
    if os.geteuid() != 0:
        return f"uid {os.geteuid()} (the grader's own user)"
    if not wanted:
        return "uid root (Python or the package is not readable by nobody); Landlock and seccomp still apply"
    os.setgroups([])
    os.setgid(NOBODY)
    os.setuid(NOBODY)
    resource.setrlimit(resource.RLIMIT_NPROC, (256, 256))
    return "uid nobody"


def landlock(read: list[str], write: list[str]) -> str:
    """Restrict the file system to reading ``read`` and reading/writing ``write``; no TCP, no outside signals."""
    abi = _libc.syscall(SYS_CREATE_RULESET, None, 0, 1)  # LANDLOCK_CREATE_RULESET_VERSION
    if abi < 1:
        return f"landlock: unavailable ({os.strerror(ctypes.get_errno())}); the submission can read what the grader's user can"
    fs = _handled_fs(abi)
    net = NET_BIND_TCP | NET_CONNECT_TCP if abi >= 4 else 0
    scoped = SCOPE_ABSTRACT_UNIX_SOCKET | SCOPE_SIGNAL if abi >= 6 else 0
    attr = struct.pack("QQQ", fs, net, scoped)[: 8 if abi < 4 else 16 if abi < 6 else 24]
    buf = ctypes.create_string_buffer(attr, len(attr))
    ruleset = _libc.syscall(SYS_CREATE_RULESET, buf, len(attr), 0)
    if ruleset < 0:
        raise OSError(ctypes.get_errno(), "landlock_create_ruleset")
    try:
        for paths, access in ((read, READ), (write, fs)):
            for path in paths:
                _add_rule(ruleset, path, access & fs)
        if _libc.prctl(PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0) != 0 or _libc.syscall(SYS_RESTRICT_SELF, ruleset, 0) != 0:
            raise OSError(ctypes.get_errno(), "landlock_restrict_self")
    finally:
        os.close(ruleset)
    extra = ", no TCP" if net else ""
    return f"landlock ABI {abi}: reads {len(read)} folders, writes only its own{extra}{', no outside signals' if scoped else ''}"


def _add_rule(ruleset: int, path: str, access: int) -> None:
    if not os.path.exists(path):
        return
    fd = os.open(path, os.O_PATH | os.O_CLOEXEC)
    try:
        rule = _PathBeneath(access if os.path.isdir(path) else access & FILE_ONLY, fd)
        if _libc.syscall(SYS_ADD_RULE, ruleset, 1, ctypes.byref(rule), 0) != 0:  # LANDLOCK_RULE_PATH_BENEATH
            raise OSError(ctypes.get_errno(), f"landlock_add_rule {path}")
    finally:
        os.close(fd)


# seccomp: (audit arch, {name: syscall number}) of the machines the filter knows
_ARCH = {
    "x86_64": (
        0xC000003E,
        {
            "fork": 57,
            "vfork": 58,
            "clone": 56,
            "clone3": 435,
            "execve": 59,
            "execveat": 322,
            "kill": 62,
            "tkill": 200,
            "tgkill": 234,
        },
    ),
    "aarch64": (
        0xC00000B7,
        {"clone": 220, "clone3": 435, "execve": 221, "execveat": 281, "kill": 129, "tkill": 130, "tgkill": 131},
    ),
}
_LD_W_ABS, _JEQ, _JSET, _JGE, _RET = 0x20, 0x15, 0x45, 0x35, 0x06
_ALLOW, _EPERM, _ENOSYS = 0x7FFF0000, 0x00050000 | 1, 0x00050000 | 38
CLONE_THREAD = 0x00010000


def _filter(arch: int, nr: dict[str, int], pid: int) -> list[tuple[int, int, int, int]]:
    """The classic-BPF program as (code, jt, jf, k) rows; seccomp_data has nr at 0, arch at 4, args[0] at 16."""
    prog = [(_LD_W_ABS, 0, 0, 4), (_JEQ, 1, 0, arch), (_RET, 0, 0, _EPERM), (_LD_W_ABS, 0, 0, 0)]
    prog += [(_JGE, 0, 1, 0x40000000), (_RET, 0, 0, _EPERM)]  # the x32 ABI is refused as a whole
    for name in ("fork", "vfork", "execve", "execveat", "tkill"):
        if name in nr:
            prog += [(_JEQ, 0, 1, nr[name]), (_RET, 0, 0, _EPERM)]
    prog += [(_JEQ, 0, 1, nr["clone3"]), (_RET, 0, 0, _ENOSYS)]  # glibc then falls back to clone
    prog += [
        (_JEQ, 0, 4, nr["clone"]),
        (_LD_W_ABS, 0, 0, 16),
        (_JSET, 0, 1, CLONE_THREAD),
        (_RET, 0, 0, _ALLOW),
        (_RET, 0, 0, _EPERM),
    ]
    prog += [(_JEQ, 1, 0, nr["kill"]), (_JEQ, 0, 3, nr["tgkill"]), (_LD_W_ABS, 0, 0, 16), (_JEQ, 1, 0, pid), (_RET, 0, 0, _EPERM)]
    return prog + [(_RET, 0, 0, _ALLOW)]


def no_processes() -> str:
    """Install the seccomp filter of :func:`_filter` for this process (threads it starts inherit it)."""
    known = _ARCH.get(platform.machine())
    if known is None:
        return f"seccomp: no filter for {platform.machine()}; the submission may start processes"
    rows = _filter(*known, os.getpid())
    code = b"".join(struct.pack("HBBI", *row) for row in rows)
    filters = ctypes.create_string_buffer(code, len(code))
    prog = struct.pack("HxxxxxxP", len(rows), ctypes.addressof(filters))
    fprog = ctypes.create_string_buffer(prog, len(prog))
    if _libc.prctl(PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0) != 0:
        return f"seccomp: unavailable ({os.strerror(ctypes.get_errno())})"
    if _libc.prctl(PR_SET_SECCOMP, SECCOMP_MODE_FILTER, ctypes.addressof(fprog), 0, 0) != 0:
        return f"seccomp: unavailable ({os.strerror(ctypes.get_errno())}); the submission may start processes"
    return "seccomp: no new processes or programs, signals only to itself"
