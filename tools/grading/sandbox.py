"""The grader's side of the sandbox: one process per (student, notebook), talked to over two pipes.

:class:`Sandbox` makes a fresh temporary folder (``lib/`` with links to ``twolink`` and to this
``grading`` package, ``work/`` the child's working folder and ``HOME``), starts ``python -I`` there in a
new session with a scrubbed environment, and sends it JSON requests (:mod:`grading.child`). Each
request has a deadline; the grader reads the child's stdout and stderr all the while and keeps only the
first :data:`OUTPUT_CAP` bytes, so a submission that prints megabytes costs nothing but its own time.
:meth:`Sandbox.close` kills the whole process group and then any process that left it (the grader is
a child subreaper, so orphans come back to it), and removes the folder.
"""

from __future__ import annotations

import ctypes
import json
import os
import secrets
import selectors
import shutil
import signal
import subprocess
import sys
import sysconfig
import tempfile
import time
from pathlib import Path

from grading import codec

OUTPUT_CAP = 64 * 1024
MESSAGE_CAP = 64 * 1024 * 1024
PASS_ENV = ("TWOLINK_QUICK", "TWOLINK_NO_NUMBA", "TWOLINK_STATIC_BUILD", "LANG")
SYSTEM_READ = [
    "/usr",
    "/lib",
    "/lib64",
    "/lib32",
    "/bin",
    "/etc",
    "/proc",
    "/sys/devices/system/cpu",
    "/dev/null",
    "/dev/urandom",
    "/dev/zero",
]
BOOT = "import sys; sys.path.insert(0, sys.argv[1]); from grading.child import main; main(int(sys.argv[2]), int(sys.argv[3]))"
PR_SET_CHILD_SUBREAPER = 36


class Died(Exception):
    """The child ended (or closed its result pipe) before it answered."""


def become_subreaper() -> None:
    """Orphaned descendants of this process are re-parented to it (Linux), so :func:`reap_orphans` finds them."""
    libc = ctypes.CDLL(None, use_errno=True)
    libc.prctl(PR_SET_CHILD_SUBREAPER, 1, 0, 0, 0)


def children() -> set[int]:
    me, found = str(os.getpid()), set()
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                status = Path(f"/proc/{entry}/status").read_text()
            except OSError:
                continue
            if any(line.split()[1:] == [me] for line in status.splitlines() if line.startswith("PPid:")):
                found.add(int(entry))
    return found


def reap_orphans(keep: set[int]) -> int:
    """Kill and reap every child of this process not in ``keep`` (a submission's escaped processes)."""
    killed = 0
    for _ in range(50):
        strays = children() - keep
        if not strays:
            break
        for pid in strays:
            try:
                os.kill(pid, signal.SIGKILL)
                os.waitpid(pid, 0)
                killed += 1
            except (ProcessLookupError, ChildProcessError):
                pass
    return killed


def _others_can_read(path: str) -> bool:
    """Whether a user other than the owner can reach ``path`` (every folder above it lets others through)."""
    p = Path(path)
    try:
        return all(q.stat().st_mode & 0o001 for q in [*p.parents, p] if q.is_dir()) and bool(p.stat().st_mode & 0o004)
    except OSError:
        return False


def _python_paths() -> set[str]:
    paths = {sys.prefix, sys.base_prefix, sys.exec_prefix, sysconfig.get_paths()["purelib"], sysconfig.get_paths()["stdlib"]}
    return {os.path.realpath(p) for p in paths}


def _read_paths() -> list[str]:
    return sorted(_python_paths() | set(SYSTEM_READ))


class Sandbox:
    """One submission's process (see the module docstring); use as a context manager."""

    def __init__(self, package_dir: Path, memory_mb: int, cpu_seconds: int, forbidden: list[str]):
        self.package_dir, self.memory_mb, self.cpu_seconds, self.forbidden = package_dir, memory_mb, cpu_seconds, forbidden
        self.root = Path(tempfile.mkdtemp(prefix="twolink-grade-"))
        self.output = bytearray()
        self.output_total = 0
        self.proc: subprocess.Popen | None = None
        self.description: list[str] = []
        self._buffer = b""
        self._pending = b""
        self.last_nonce = ""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def _prepare(self) -> tuple[Path, Path]:
        lib, work = self.root / "lib", self.root / "work"
        lib.mkdir()
        work.mkdir()
        (lib / "twolink").symlink_to(self.package_dir.resolve(), target_is_directory=True)
        (lib / "grading").symlink_to(Path(__file__).resolve().parent, target_is_directory=True)
        self.drop_root = os.geteuid() == 0 and all(_others_can_read(p) for p in [*_python_paths(), str(self.package_dir)])
        if self.drop_root:  # the child becomes nobody; its folder must be its own
            os.chmod(self.root, 0o755)
            os.chown(work, 65534, 65534)
        return lib, work

    def _env(self, work: Path) -> dict[str, str]:
        env = {k: os.environ[k] for k in PASS_ENV if k in os.environ}
        env.update(
            PATH="/usr/bin:/bin",
            HOME=str(work),
            TMPDIR=str(work),
            MPLBACKEND="Agg",
            PYTHONDONTWRITEBYTECODE="1",
            PYTHONUNBUFFERED="1",
        )
        env.update(
            MPLCONFIGDIR=str(work / ".matplotlib"), IPYTHONDIR=str(work / ".ipython"), NUMBA_CACHE_DIR=str(work / ".numba")
        )
        env.update({k: "1" for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS")})
        return env

    def start(self) -> list[str]:
        """Start the child and confine it; returns what the child did to itself (``ready``'s ``sandbox``)."""
        lib, work = self._prepare()
        cmd_r, self.cmd_w = os.pipe()
        self.res_r, res_w = os.pipe()
        argv = [sys.executable, "-I", "-c", BOOT, str(lib), str(cmd_r), str(res_w)]
        self.proc = subprocess.Popen(
            argv, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
            pass_fds=(cmd_r, res_w), start_new_session=True, env=self._env(work), cwd=work,
        )  # fmt: skip
        os.close(cmd_r)
        os.close(res_w)
        os.set_blocking(self.cmd_w, False)
        start = {"op": "start", "forbidden": self.forbidden, "work": str(work), "memory_mb": self.memory_mb}
        start.update(
            cpu_seconds=self.cpu_seconds,
            drop_root=self.drop_root,
            read=_read_paths() + [str(self.package_dir.resolve()), str(lib)],
            write=[str(work)],
        )
        answer = self.request(start, timeout=120)
        if answer is None:
            raise Died("the sandbox did not start within 120 s")
        self.description = answer.get("sandbox", [])
        return self.description

    def request(self, message: dict, timeout: float) -> dict | None:
        """Send one request and wait up to ``timeout`` s for its answer (None if none came in time)."""
        nonce = self.last_nonce = secrets.token_hex(8)
        self._pending = (json.dumps({**message, "nonce": nonce}) + "\n").encode("utf-8")
        return self.wait(nonce, timeout)

    def wait(self, nonce: str, timeout: float) -> dict | None:
        """Answers with another nonce (stale, or forged by the submission) are dropped."""
        deadline = time.monotonic() + timeout
        with selectors.DefaultSelector() as sel:
            sel.register(self.res_r, selectors.EVENT_READ, "result")
            sel.register(self.proc.stdout, selectors.EVENT_READ, "output")
            if self._pending:
                sel.register(self.cmd_w, selectors.EVENT_WRITE, "command")
            while (left := deadline - time.monotonic()) > 0:
                for key, _ in sel.select(left):
                    answer = self._handle(key.data, sel, nonce)
                    if answer is not None:
                        return answer
        return None

    def _handle(self, what: str, sel, nonce: str) -> dict | None:
        if what == "command":
            sent = os.write(self.cmd_w, self._pending)
            self._pending = self._pending[sent:]
            if not self._pending:
                sel.unregister(self.cmd_w)
            return None
        if what == "output":
            chunk = os.read(self.proc.stdout.fileno(), 65536)
            if not chunk:
                sel.unregister(self.proc.stdout)
            self.output_total += len(chunk)
            self.output += chunk[: max(0, OUTPUT_CAP - len(self.output))]
            return None
        chunk = os.read(self.res_r, 1 << 20)
        if not chunk:
            raise Died(self.exit_reason())
        self._buffer += chunk
        if len(self._buffer) > MESSAGE_CAP:
            raise Died("the submission sent an answer larger than 64 MB")
        while b"\n" in self._buffer:
            line, self._buffer = self._buffer.split(b"\n", 1)
            try:
                answer = json.loads(line)
            except ValueError:
                continue
            if isinstance(answer, dict) and answer.get("nonce") == nonce:
                return answer
        return None

    def exit_reason(self) -> str:
        """Why the child ended, in words (exit code, or the signal and what usually sends it)."""
        try:
            code = self.proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            return "the process closed its result pipe"
        if code >= 0:
            return f"the process exited with code {code}"
        name = signal.Signals(-code).name
        why = {"SIGXCPU": " (its CPU time ran out)", "SIGKILL": " (killed: CPU or memory limit)", "SIGSEGV": " (crashed)"}
        return f"the process was ended by {name}{why.get(name, '')}"

    def interrupt(self) -> None:
        """KeyboardInterrupt in the running cell or call (what Jupyter's interrupt button does)."""
        if self.proc and self.proc.poll() is None:
            os.kill(self.proc.pid, signal.SIGINT)

    def close(self) -> None:
        """Kill the process group, then any escaped descendant; remove the temporary folder."""
        if self.proc is not None:
            try:
                os.killpg(self.proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            self.proc.wait()
            for fd in (self.cmd_w, self.res_r):
                os.close(fd)
            self.proc.stdout.close()
            self.proc = None
        shutil.rmtree(self.root, ignore_errors=True)

    def decoded(self, answer: dict, key: str = "value"):
        """The answer's value, decoded safely in the grader (dataclasses as :class:`~grading.codec.Record`)."""
        return codec.decode(answer[key])
