"""Suite-wide guard: no test may change the committed results under studies/results (every test writes
into its own temporary folder). The folder's files are fingerprinted (size and modification time) when the
session starts and compared when it ends; a change fails the session, naming the files."""

from __future__ import annotations

from pathlib import Path

import pytest

RESULTS = Path(__file__).resolve().parents[1] / "studies" / "results"


def _fingerprint() -> dict[str, tuple[int, int]]:
    out = {}
    for path in RESULTS.rglob("*"):
        if path.is_file() and "__pycache__" not in path.parts:
            st = path.stat()
            out[str(path.relative_to(RESULTS))] = (st.st_size, st.st_mtime_ns)
    return out


def pytest_sessionstart(session: pytest.Session) -> None:
    session.config._committed_results = _fingerprint()  # type: ignore[attr-defined]


def pytest_sessionfinish(session: pytest.Session, exitstatus: int) -> None:
    before = getattr(session.config, "_committed_results", None)
    if before is None:
        return
    after = _fingerprint()
    changed = sorted(k for k in set(before) | set(after) if before.get(k) != after.get(k))
    if changed:
        print(f"\nthe tests changed committed results under {RESULTS}: {', '.join(changed[:10])}"
              + (f" and {len(changed) - 10} more" if len(changed) > 10 else ""))
        session.exitstatus = pytest.ExitCode.TESTS_FAILED
