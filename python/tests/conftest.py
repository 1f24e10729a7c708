"""Shared fixtures: the repository, the `v2g` binary the results are compared with, and a
checkpoint trained once with the test configuration (or V2G_CHECKPOINT)."""

import json
import os
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def repo() -> Path:
    return REPO


@pytest.fixture(scope="session")
def v2g_bin() -> Path:
    """V2G_BIN, or the newest of the CI and release builds."""
    if "V2G_BIN" in os.environ:
        return Path(os.environ["V2G_BIN"]).resolve()
    built = [p for p in (REPO / "target/ci/v2g", REPO / "target/release/v2g") if p.exists()]
    if not built:
        pytest.fail("no v2g binary: run `cargo build --release` or set V2G_BIN")
    return max(built, key=lambda p: p.stat().st_mtime)


def run_cli(v2g_bin: Path, *args: str, cwd: Path = REPO) -> subprocess.CompletedProcess:
    return subprocess.run([str(v2g_bin), *args], cwd=cwd, capture_output=True, text=True)


@pytest.fixture(scope="session")
def checkpoint(v2g_bin, tmp_path_factory) -> Path:
    """V2G_CHECKPOINT, or configs/picnn-test.toml trained into a temporary folder."""
    if "V2G_CHECKPOINT" in os.environ:
        return Path(os.environ["V2G_CHECKPOINT"]).resolve()
    out = tmp_path_factory.mktemp("train")
    text = (REPO / "configs/picnn-test.toml").read_text()
    text = (
        text.replace('"data/processed"', json.dumps(str(REPO / "target/test-processed")))
        .replace('"data/', f'"{REPO}/data/')
        .replace('"checkpoints/picnn-test"', json.dumps(str(out / "ckpt")))
    )
    config = out / "picnn-test.toml"
    config.write_text(text)
    done = run_cli(v2g_bin, "train", "--config", str(config), "--quiet")
    assert done.returncode == 0, done.stderr
    return out / "ckpt"


@pytest.fixture(scope="session")
def model(checkpoint):
    import v2g

    return v2g.Model.load(checkpoint)
