"""The package as a user gets it: the release wheel, installed by pip into a fresh virtual
environment outside the repository, runs ``stereors demo`` and reproduces cv2's StereoBM and
StereoSGBM on a real pair; the sdist carries what a source build needs.

The wheel is built with ``maturin build --release`` into the repository's own cargo target
folder, the one ``maturin develop --release`` (``make setup``) fills, so after ``make setup``
cargo finds the extension up to date and only the wheel is packed (seconds, not a rebuild).
The fresh environment gets its dependencies (numpy, opencv, ...) from this interpreter's
site-packages through a ``.pth`` file listing links to them, leaving out this checkout's own
editable stereors: nothing is downloaded, and ``pip check`` still verifies that the wheel's
declared requirement ranges accept the versions present.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import sysconfig
import tarfile
import textwrap
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
TIMEOUT_S = 600  # a cold release build (fat LTO) on two shared cores; warm it is seconds


def cargo_version() -> str:
    match = re.search(r'^version\s*=\s*"([^"]+)"', (REPO / "Cargo.toml").read_text(), re.MULTILINE)
    assert match, "Cargo.toml has no package version"
    return match.group(1)


def run(cmd: list[str], cwd: Path, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    proc = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=TIMEOUT_S)
    assert proc.returncode == 0, f"{' '.join(cmd)} failed ({proc.returncode}):\n{proc.stdout}\n{proc.stderr}"
    return proc


def is_this_checkouts_stereors(entry: Path) -> bool:
    """The editable install of this checkout (``maturin develop``): its .pth and dist-info."""
    return entry.name.lower().startswith(("stereors", "_stereors"))


def link_dependencies(target: Path) -> Path:
    """Links to this interpreter's installed distributions, minus stereors and .pth files."""
    target.mkdir()
    for site in {sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]}:
        for entry in Path(site).iterdir():
            if is_this_checkouts_stereors(entry) or entry.suffix == ".pth" or entry.name == "__pycache__":
                continue
            link = target / entry.name
            if not link.exists():
                link.symlink_to(entry, target_is_directory=entry.is_dir())
    return target


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("wheel")
    env = dict(os.environ, VIRTUAL_ENV=str(Path(sys.executable).parent.parent))
    run([sys.executable, "-m", "maturin", "build", "--release", "--quiet", "--out", str(out),
         "--interpreter", sys.executable], cwd=REPO, env=env)  # fmt: skip
    wheels = list(out.glob("*.whl"))
    assert len(wheels) == 1, wheels
    return wheels[0]


def test_wheel_is_one_abi3_wheel_with_the_cargo_version(wheel):
    name, version, python_tag, abi_tag, _platform = wheel.stem.split("-")
    assert name == "stereors" and version == cargo_version()
    assert (python_tag, abi_tag) == ("cp310", "abi3"), "one wheel for every CPython >= 3.10"


def test_wheel_ships_the_station_page(wheel):
    import zipfile

    with zipfile.ZipFile(wheel) as z:
        names = set(z.namelist())
    for page_file in ("index.html", "station.js", "station.css"):
        assert f"stereors/station/static/{page_file}" in names, f"{page_file} missing from {wheel.name}"
    metadata = next(n for n in names if n.endswith(".dist-info/METADATA"))
    with zipfile.ZipFile(wheel) as z:
        text = z.read(metadata).decode()
    assert "Provides-Extra: station" in text and "starlette" in text


def test_wheel_in_a_fresh_venv_runs_the_demo_and_matches_cv2(wheel, tmp_path, test_data):
    venv = tmp_path / "venv"
    run([sys.executable, "-m", "venv", "--without-pip", str(venv)], cwd=tmp_path)
    python = venv / "bin" / "python"
    site = Path(run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                    cwd=tmp_path).stdout.strip())  # fmt: skip
    (site / "_dependencies_from_the_test_runner.pth").write_text(f"{link_dependencies(tmp_path / 'deps')}\n")
    # This interpreter's pip installs into the new environment (pip's --python), so the venv
    # needs no pip of its own; --no-index: the dependencies are the linked ones.
    run([sys.executable, "-m", "pip", "--python", str(python), "install", "--quiet", "--no-index",
         "--no-deps", str(wheel)], cwd=tmp_path)  # fmt: skip
    run([sys.executable, "-m", "pip", "--python", str(python), "check"], cwd=tmp_path)

    work = tmp_path / "work"  # outside the repository: `import stereors` cannot find the source tree
    work.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    version = run([str(venv / "bin" / "stereors"), "--version"], cwd=work, env=env)
    assert version.stdout.split() == ["stereors", cargo_version()]
    demo = run([str(venv / "bin" / "stereors"), "demo", "-o", "demo"], cwd=work, env=env)
    assert "GED grid" in demo.stdout
    assert (work / "demo" / "ged_grid.png").stat().st_size > 0

    check = textwrap.dedent(
        f"""
        import sys
        from pathlib import Path
        import cv2, numpy as np, stereors
        assert Path(stereors.__file__).resolve().is_relative_to({str(site.resolve())!r}), stereors.__file__
        assert stereors.__version__ == {cargo_version()!r}, stereors.__version__
        folder = Path({str(test_data / "middlebury_v2_eval_cones")!r})
        left = cv2.imread(str(folder / "imL.png"), cv2.IMREAD_GRAYSCALE)
        right = cv2.imread(str(folder / "imR.png"), cv2.IMREAD_GRAYSCALE)
        bm = dict(numDisparities=64, blockSize=15)
        np.testing.assert_array_equal(stereors.StereoBM.create(**bm).compute(left, right),
                                      cv2.StereoBM.create(**bm).compute(left, right))
        sgbm = dict(minDisparity=0, numDisparities=64, blockSize=5, P1=200, P2=800, disp12MaxDiff=1,
                    uniquenessRatio=10, speckleWindowSize=50, speckleRange=2)
        for mode in (cv2.StereoSGBM_MODE_SGBM, cv2.StereoSGBM_MODE_SGBM_3WAY):
            np.testing.assert_array_equal(stereors.StereoSGBM.create(**sgbm, mode=mode).compute(left, right),
                                          cv2.StereoSGBM.create(**sgbm, mode=mode).compute(left, right))
        print("identical to cv2")
        """
    )
    assert "identical to cv2" in run([str(python), "-c", check], cwd=work, env=env).stdout


def test_sdist_has_what_a_source_build_needs(tmp_path):
    run([sys.executable, "-m", "maturin", "sdist", "--out", str(tmp_path)], cwd=REPO)
    (sdist,) = tmp_path.glob("stereors-*.tar.gz")
    assert sdist.name == f"stereors-{cargo_version()}.tar.gz"
    with tarfile.open(sdist) as tar:
        names = {n.split("/", 1)[1] for n in tar.getnames() if "/" in n}
    for needed in ("pyproject.toml", "Cargo.toml", "Cargo.lock", "rust/src/lib.rs", "python/stereors/__init__.py",
                   "python/stereors/_core.pyi", "python/stereors/py.typed", "PKG-INFO"):  # fmt: skip
        assert needed in names, f"{needed} missing from {sdist.name}"
    assert not any(n.startswith(("target/", ".venv/")) or n.endswith(".so") for n in names)
