"""Fixtures: the grasplab binary (GRASPLAB_BIN, default target/debug/grasplab), the repository's
examples, and a real `grasplab serve` on a fresh SQLite file and a free port, with an API token."""

from __future__ import annotations

import os
import pathlib
import re
import subprocess
import tempfile
import time
from typing import Iterator, Tuple

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"


def _binary() -> pathlib.Path:
    return pathlib.Path(os.environ.get("GRASPLAB_BIN", ROOT / "target" / "debug" / "grasplab"))


@pytest.fixture(scope="session")
def grasplab_bin() -> pathlib.Path:
    path = _binary()
    if not path.exists():
        pytest.skip(f"{path} is not built (cargo build, or set GRASPLAB_BIN)")
    return path


@pytest.fixture(scope="session")
def examples() -> pathlib.Path:
    return EXAMPLES


def run_cli(binary: pathlib.Path, *args: str, stdin: str | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([str(binary), *args], input=stdin, capture_output=True, text=True, timeout=600)


@pytest.fixture(scope="session")
def server(grasplab_bin: pathlib.Path) -> Iterator[Tuple[str, str]]:
    """(base URL, token) of a `grasplab serve` on a temporary database, stopped after the session."""
    with tempfile.TemporaryDirectory() as tmp:
        db = f"sqlite://{tmp}/grasplab.db"
        token = subprocess.run(
            [str(grasplab_bin), "token", "--database-url", db, "create", "--name", "pytest"],
            capture_output=True, text=True, check=True, timeout=60,
        ).stdout.strip()
        log_path = pathlib.Path(tmp) / "server.log"
        with open(log_path, "w") as log:
            proc = subprocess.Popen(
                [str(grasplab_bin), "serve", "--listen", "127.0.0.1:0", "--database-url", db,
                 "--workers", "2", "--threads", "1", "--rate-limit", "0"],
                stderr=log, stdout=subprocess.DEVNULL, env={**os.environ, "RUST_LOG": "warn"},
            )
        try:
            base = None
            deadline = time.monotonic() + 30
            while base is None and time.monotonic() < deadline:
                m = re.search(r"^listening on (\S+)$", log_path.read_text(), re.M)
                if m:
                    base = m.group(1)
                elif proc.poll() is not None:
                    break
                else:
                    time.sleep(0.05)
            if base is None:
                raise RuntimeError(f"grasplab serve gave no address:\n{log_path.read_text()}")
            yield base, token
        finally:
            proc.terminate()
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
