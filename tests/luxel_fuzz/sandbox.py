"""Running luxel's readers on generated files in a child process, under a memory cap and
a time limit.

A :class:`Case` is a small folder of files (bytes, symbolic links, named pipes, folders)
and the one a reader is pointed at. :meth:`Sandbox.run` writes it to a fresh temporary
folder and hands it to the worker (``worker.py``), a child process whose address space
is capped with ``resource.setrlimit(RLIMIT_AS)``; the child stays up across cases, so
its imports are paid once. A child that does not answer within the time limit is
killed and counted as ``timeout``; one that dies is ``crashed``; both are restarted on
the next case.

Outcomes: ``loaded`` and ``error`` (a :class:`luxel.errors.LuxelError`) are what a
reader may do; ``message`` (a LuxelError of several lines, or one over
:data:`MAX_MESSAGE` characters), ``exception``, ``warning``, ``memory``, ``timeout`` and
``crashed`` are failures.
"""

from __future__ import annotations

import atexit
import base64
import importlib.util
import json
import os
import select
import shutil
import subprocess
import sys
import tempfile
import time
import zlib
from dataclasses import dataclass, field
from pathlib import Path

__all__ = [
    "ACCEPTED",
    "Case",
    "Fifo",
    "Folder",
    "Link",
    "MAX_MESSAGE",
    "MEMORY_LIMIT",
    "Outcome",
    "Sandbox",
    "TIME_LIMIT",
    "sandbox",
]

#: The child's address-space cap: 2 GiB (luxel, numpy and Numba imported take ~0.35).
MEMORY_LIMIT = 2 << 30
#: Seconds one case may take; the files are a few kilobytes, so any reader that needs
#: this long is looping or allocating without bound.
TIME_LIMIT = float(os.environ.get("LUXEL_FUZZ_TIME_LIMIT", "20"))
#: Seconds the child may take to start (imports, and the Radiance decoder's compile
#: after a source change).
START_LIMIT = 600.0
#: Longest error message accepted: an error quotes what it names, not the file.
MAX_MESSAGE = 1000
#: What a reader may do with any input.
ACCEPTED = ("loaded", "error")

_WORKER = Path(__file__).with_name("worker.py")


@dataclass(frozen=True)
class Link:
    """A symbolic link to ``target`` (may dangle, loop, or name a device)."""

    target: str


@dataclass(frozen=True)
class Fifo:
    """A named pipe: opening it for reading blocks until someone writes."""


@dataclass(frozen=True)
class Folder:
    """An empty folder where a file is expected."""


@dataclass
class Case:
    """Files to write into a fresh folder, and which reader to point at which of them.

    Attributes
    ----------
    reader : str
        ``scene``, ``mesh``, ``image``, ``decode`` or ``checkpoint`` (see ``worker.py``).
    entry : str
        The file the reader is given, relative to the folder.
    files : dict of str to bytes, Link, Fifo or Folder
        Relative path -> content.
    options : dict
        Keyword arguments for the reader (``srgb`` for images).
    label : str
        The input class, for the long run's table.
    """

    reader: str
    entry: str
    files: dict[str, bytes | Link | Fifo | Folder]
    options: dict = field(default_factory=dict)
    label: str = ""

    def __repr__(self) -> str:
        # Short, for Hypothesis's report; the failure message carries snippet().
        shown = {
            n: f"<{len(c)} bytes>" if isinstance(c, bytes) else c
            for n, c in self.files.items()
        }
        return f"Case({self.reader!r}, {self.entry!r}, {shown}, {self.options})"

    def write(self, folder: Path) -> Path:
        """Create the files under ``folder``; return the entry's path."""
        for name, content in self.files.items():
            path = folder / name
            path.parent.mkdir(parents=True, exist_ok=True)
            if isinstance(content, Link):
                os.symlink(content.target, path)
            elif isinstance(content, Fifo):
                os.mkfifo(path)
            elif isinstance(content, Folder):
                path.mkdir(exist_ok=True)
            else:
                path.write_bytes(content)
        return folder / self.entry

    def snippet(self) -> str:
        """Python that recreates the files in the current folder and runs the reader."""
        lines = ["import base64, os, zlib", "from pathlib import Path", ""]
        for name, content in self.files.items():
            lines.append(f"Path({name!r}).parent.mkdir(parents=True, exist_ok=True)")
            if isinstance(content, Link):
                lines.append(f"os.symlink({content.target!r}, {name!r})")
            elif isinstance(content, Fifo):
                lines.append(f"os.mkfifo({name!r})")
            elif isinstance(content, Folder):
                lines.append(f"Path({name!r}).mkdir()")
            elif len(content) > 600:  # compressed, so that bombs stay short
                packed = base64.b64encode(zlib.compress(content, 9)).decode()
                lines.append(
                    f"Path({name!r}).write_bytes(zlib.decompress("
                    f"base64.b64decode({packed!r})))"
                )
            else:
                lines.append(f"Path({name!r}).write_bytes({content!r})")
        call = {
            "scene": "import luxel; luxel.load({p}{o})",
            "mesh": "from luxel.io.meshes import load_mesh; load_mesh({p})",
            "image": "from luxel.io.images import read_image; read_image({p}{o})",
            "decode": "from luxel.io.images import decode_image; "
            "decode_image(Path({p}).read_bytes(){o})",
            "checkpoint": "from luxel.rendering.checkpoint import load_checkpoint; "
            "load_checkpoint({p})",
        }[self.reader]
        opts = "".join(f", {k}={v!r}" for k, v in self.options.items())
        lines += ["", call.format(p=repr(self.entry), o=opts)]
        return "\n".join(lines) + "\n"


@dataclass
class Outcome:
    """What a reader did with one case (the worker's reply, plus the parent's view)."""

    outcome: str
    message: str = ""
    type: str = ""
    where: str = ""
    wrapped: str | None = None
    traceback: str = ""
    seconds: float = 0.0

    @property
    def ok(self) -> bool:
        return self.outcome in ACCEPTED

    def signature(self, reader: str) -> tuple[str, str, str, str]:
        """What tells one fault from another: the reader, the outcome, the exception
        and the line of luxel it came from."""
        return (reader, self.outcome, self.type or self.wrapped or "", self.where)

    def describe(self) -> str:
        parts = [self.outcome]
        if self.type:
            parts.append(self.type)
        if self.where:
            parts.append(f"at {self.where}")
        text = " ".join(parts)
        if self.message:
            text += f": {self.message[:400]}"
        if self.traceback:
            text += "\n" + self.traceback
        return text


class Sandbox:
    """One worker process at a time, restarted after a timeout or a crash."""

    def __init__(self, memory: int = MEMORY_LIMIT, seconds: float = TIME_LIMIT) -> None:
        self.memory, self.seconds = memory, seconds
        self.proc: subprocess.Popen | None = None
        self.stderr = None
        self.root = Path(tempfile.mkdtemp(prefix="luxel-fuzz-"))
        self.count = 0

    # ---- the child ----

    def _start(self) -> None:
        spec = importlib.util.find_spec("luxel")
        src = str(Path(spec.origin).parents[1]) if spec and spec.origin else ""
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join(
            p for p in (src, env.get("PYTHONPATH", "")) if p
        )
        # One thread each: the child is small, and BLAS pools reserve address space.
        for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "NUMBA_NUM_THREADS"):
            env[var] = "1"
        self.stderr = tempfile.TemporaryFile()
        self.proc = subprocess.Popen(
            [sys.executable, str(_WORKER), str(self.memory)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=self.stderr,
            env=env,
            bufsize=0,
            cwd=self.root,
        )
        line = self._readline(START_LIMIT)
        if line != b"ready\n":
            raise RuntimeError(f"fuzz worker did not start: {line!r}\n{self._stderr()}")

    def _readline(self, seconds: float) -> bytes | None:
        """One line from the child, or None when it times out or closes stdout."""
        assert self.proc is not None and self.proc.stdout is not None
        fd = self.proc.stdout.fileno()
        buf = b""
        end = time.monotonic() + seconds
        while not buf.endswith(b"\n"):
            left = end - time.monotonic()
            if left <= 0 or not select.select([fd], [], [], left)[0]:
                return None
            chunk = os.read(fd, 65536)
            if not chunk:
                return buf or b""
            buf += chunk
        return buf

    def _stderr(self) -> str:
        if self.stderr is None:
            return ""
        self.stderr.seek(0)
        return self.stderr.read()[-3000:].decode("utf-8", "replace")

    def _stop(self) -> None:
        if self.proc is not None:
            if self.proc.poll() is None:
                self.proc.kill()
            self.proc.wait()
            for pipe in (self.proc.stdin, self.proc.stdout):
                if pipe is not None:
                    try:
                        pipe.close()
                    except BrokenPipeError:  # the child died with our request unread
                        pass
            self.proc = None
        if self.stderr is not None:
            self.stderr.close()
            self.stderr = None

    def close(self) -> None:
        self._stop()
        shutil.rmtree(self.root, ignore_errors=True)

    # ---- cases ----

    def run(self, case: Case, seconds: float | None = None) -> Outcome:
        """The outcome of ``case``, in ``seconds`` (default: the sandbox's limit)."""
        seconds = self.seconds if seconds is None else seconds
        if self.proc is None or self.proc.poll() is not None:
            self._stop()
            self._start()
        assert self.proc is not None and self.proc.stdin is not None
        self.count += 1
        folder = self.root / f"case{self.count}"
        folder.mkdir()
        try:
            path = case.write(folder)
            request = {"reader": case.reader, "path": str(path), "options": case.options}
            start = time.monotonic()
            try:
                self.proc.stdin.write((json.dumps(request) + "\n").encode())
            except BrokenPipeError:
                line = b""
            else:
                line = self._readline(seconds)
            if line is None:
                self._stop()
                return Outcome(
                    "timeout",
                    seconds=time.monotonic() - start,
                    message=f"no answer within {seconds:g} s",
                )
            if not line:
                code = self.proc.wait()
                tail = self._stderr()
                self._stop()
                how = f"signal {-code}" if code < 0 else f"exit status {code}"
                return Outcome(
                    "crashed",
                    message=f"the reader's process died ({how})",
                    traceback=tail,
                )
            out = Outcome(**json.loads(line))
            out.message = out.message.replace(f"{folder}/", "")
        finally:
            shutil.rmtree(folder, ignore_errors=True)
        if out.outcome == "error" and (
            "\n" in out.message or len(out.message) > MAX_MESSAGE
        ):
            out.outcome = "message"
        return out


_SANDBOX: Sandbox | None = None


def sandbox() -> Sandbox:
    """The process-wide sandbox (started on first use, closed at exit)."""
    global _SANDBOX
    if _SANDBOX is None:
        _SANDBOX = Sandbox()
        atexit.register(_SANDBOX.close)
    return _SANDBOX
