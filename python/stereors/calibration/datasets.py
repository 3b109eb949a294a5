"""Rigs of public stereo data sets, read from the calibration files they ship.

* Middlebury 2014 (MiddEval3) and ETH3D two-view ``calib.txt``: ``cam0=[f 0 cx; 0 f cy; 0 0 1]``,
  ``cam1=[...]``, ``doffs`` (cx1 - cx0, pixels), ``baseline`` in millimetres, ``width``,
  ``height`` and optional ``ndisp``, ``vmin``, ``vmax`` ... (Scharstein et al., GCPR 2014;
  ETH3D uses the same format, Schöps et al., CVPR 2017). Depth Z = f B / (d + doffs).
* KITTI ``calib_cam_to_cam.txt``: the rectified projections ``P_rect_02`` / ``P_rect_03`` of the
  colour cameras (3x4, ``P[0, 3] = -f * x`` of the camera's centre in the rectified reference
  frame, metres) and their rectified size ``S_rect_02`` (Geiger et al., CVPR 2012).

Every reader returns a :class:`~stereors.StereoRig` with the baseline in metres; a file that
does not say what a rig needs raises :class:`stereors.StereoError` naming the file and the key.
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Any

import numpy as np

from .._io import read_regular, regular_file
from ..errors import StereoError
from ..rig import StereoRig

__all__ = ["read_calib_txt", "read_kitti_calib", "read_dataset_calibration", "calib_txt_fields"]

_MM = 1e-3  # Middlebury and ETH3D give the baseline in millimetres


def _path(path: Any, name: str = "path") -> Path:
    if not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"{name} must be a str or os.PathLike, got {type(path).__name__}")
    return regular_file(path, f"{name}: calibration file")


def _matrix(text: str, rows: int, cols: int, where: str) -> np.ndarray:
    numbers = re.split(r"[\s;,\[\]]+", text.strip())
    try:
        values = [float(v) for v in numbers if v]
    except ValueError:
        raise StereoError(f"{where} must hold numbers, got {text!r}") from None
    if len(values) != rows * cols:
        raise StereoError(f"{where} must hold {rows * cols} numbers, got {len(values)}")
    m = np.array(values, dtype=np.float64).reshape(rows, cols)
    if not np.all(np.isfinite(m)):
        raise StereoError(f"{where} must be finite, got {text!r}")
    return m


def calib_txt_fields(path: str | os.PathLike[str]) -> dict[str, str]:
    """The ``key=value`` lines of a Middlebury / ETH3D ``calib.txt``, as text (keys in lower case)."""
    p = _path(path)
    fields: dict[str, str] = {}
    for line in read_regular(p, "calibration file").decode("utf-8", errors="replace").splitlines():
        if "=" in line:
            key, _, value = line.partition("=")
            fields[key.strip().lower()] = value.strip()
    return fields


def read_calib_txt(path: str | os.PathLike[str], *, baseline_unit: float = _MM) -> StereoRig:
    """The rig of a Middlebury 2014 or ETH3D two-view ``calib.txt``.

    Parameters
    ----------
    path : str or os.PathLike
        The ``calib.txt`` file.
    baseline_unit : float
        Metres per unit of the file's ``baseline`` (1e-3: both data sets write millimetres).

    Returns
    -------
    StereoRig
        f and cx, cy of ``cam0`` (the left, reference camera), B in metres, ``doffs`` from the
        file (or ``cam1``'s cx - ``cam0``'s cx when the file has none), width and height.

    Raises
    ------
    StereoError
        When a key is missing or malformed, or the cameras are not a rectified pair (focal
        lengths or cy differ by more than 1e-6 relative).
    """
    fields = calib_txt_fields(path)
    where = str(path)
    for key in ("cam0", "cam1", "baseline", "width", "height"):
        if key not in fields:
            raise StereoError(f"{where}: no '{key}=' line; not a Middlebury/ETH3D calib.txt")
    k0 = _matrix(fields["cam0"], 3, 3, f"{where}: cam0")
    k1 = _matrix(fields["cam1"], 3, 3, f"{where}: cam1")
    f0, f1 = k0[0, 0], k1[0, 0]
    if not np.isclose(f0, f1, rtol=1e-6) or not np.isclose(k0[1, 1], f0, rtol=1e-6):
        raise StereoError(f"{where}: cam0 and cam1 must share one focal length (fx = fy), got {f0}, {k0[1, 1]}, {f1}")
    if not np.isclose(k0[1, 2], k1[1, 2], rtol=1e-6, atol=1e-6):
        raise StereoError(f"{where}: cam0 and cam1 must share cy (a rectified pair), got {k0[1, 2]} and {k1[1, 2]}")
    numbers = {}
    for key in ("baseline", "width", "height", "doffs"):
        if key in fields:
            try:
                numbers[key] = float(fields[key])
            except ValueError:
                raise StereoError(f"{where}: {key} must be a number, got {fields[key]!r}") from None
    doffs = numbers.get("doffs", float(k1[0, 2] - k0[0, 2]))
    width, height = numbers["width"], numbers["height"]
    if width != int(width) or height != int(height):
        raise StereoError(f"{where}: width and height must be whole pixels, got {width} x {height}")
    return StereoRig(
        focal_px=float(f0),
        baseline=numbers["baseline"] * baseline_unit,
        cx=float(k0[0, 2]),
        cy=float(k0[1, 2]),
        width=int(width),
        height=int(height),
        doffs=doffs,
    )


def read_kitti_calib(path: str | os.PathLike[str], *, left: str = "02", right: str = "03") -> StereoRig:
    """The rig of the rectified KITTI camera pair ``left`` / ``right`` in a ``calib_cam_to_cam.txt``.

    The baseline is ``(P_left[0, 3] - P_right[0, 3]) / f`` metres (KITTI's rectified projections
    carry ``-f x`` of each camera's centre); ``doffs`` is the difference of their cx (0 in
    KITTI's files); the size is ``S_rect_<left>``. The defaults are the colour cameras of the
    KITTI stereo benchmarks (image_2 left, image_3 right).

    Raises
    ------
    StereoError
        When a key is missing or malformed or the two projections are not a rectified pair.
    """
    p = _path(path)
    where = str(path)
    fields: dict[str, str] = {}
    for line in read_regular(p, "calibration file").decode("utf-8", errors="replace").splitlines():
        if ":" in line:
            key, _, value = line.partition(":")
            fields[key.strip()] = value.strip()
    for key in (f"P_rect_{left}", f"P_rect_{right}", f"S_rect_{left}"):
        if key not in fields:
            raise StereoError(f"{where}: no '{key}:' line; not a KITTI calib_cam_to_cam.txt for cameras {left}/{right}")
    pl = _matrix(fields[f"P_rect_{left}"], 3, 4, f"{where}: P_rect_{left}")
    pr = _matrix(fields[f"P_rect_{right}"], 3, 4, f"{where}: P_rect_{right}")
    size = _matrix(fields[f"S_rect_{left}"], 1, 2, f"{where}: S_rect_{left}")[0]
    f = pl[0, 0]
    if not (np.isclose(pr[0, 0], f, rtol=1e-6) and np.isclose(pl[1, 1], f, rtol=1e-6)):
        raise StereoError(f"{where}: P_rect_{left} and P_rect_{right} must share one focal length")
    if not np.isclose(pl[1, 2], pr[1, 2], rtol=1e-6, atol=1e-6):
        raise StereoError(f"{where}: P_rect_{left} and P_rect_{right} must share cy (a rectified pair)")
    baseline = (pl[0, 3] - pr[0, 3]) / f
    if not baseline > 0:
        raise StereoError(f"{where}: camera {right} is not to the right of camera {left} (baseline {baseline} m)")
    return StereoRig(
        focal_px=float(f),
        baseline=float(baseline),
        cx=float(pl[0, 2]),
        cy=float(pl[1, 2]),
        width=int(round(size[0])),
        height=int(round(size[1])),
        doffs=float(pr[0, 2] - pl[0, 2]),
    )


def read_dataset_calibration(path: str | os.PathLike[str]) -> StereoRig:
    """The rig of a data set's calibration file, whichever format it is in.

    ``calib.txt`` with ``cam0=`` lines (Middlebury 2014, ETH3D) or a KITTI
    ``calib_cam_to_cam`` file with ``P_rect_02:`` lines (cameras 02 / 03); see
    :func:`read_calib_txt` and :func:`read_kitti_calib`.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> text = "cam0=[1000 0 300; 0 1000 250; 0 0 1]\\ncam1=[1000 0 330; 0 1000 250; 0 0 1]\\n"
    >>> text += "doffs=30\\nbaseline=190\\nwidth=740\\nheight=500\\n"
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = pathlib.Path(tmp) / "calib.txt"
    ...     _ = path.write_text(text)
    ...     rig = read_dataset_calibration(path)
    >>> rig.focal_px, rig.baseline, rig.doffs, rig.size
    (1000.0, 0.19, 30.0, (740, 500))
    """
    p = _path(path)
    text = read_regular(p, "calibration file").decode("utf-8", errors="replace")
    if re.search(r"^\s*cam0\s*=", text, re.MULTILINE):
        return read_calib_txt(p)
    if re.search(r"^\s*P_rect_02\s*:", text, re.MULTILINE):
        return read_kitti_calib(p)
    raise StereoError(f"{p}: neither a Middlebury/ETH3D calib.txt (cam0=) nor a KITTI calib_cam_to_cam (P_rect_02:)")
