"""Write the example logs of every supported format from the plain CSVs beside this file.

The plain CSVs (``paper-al-beam-ringdown.csv``, ``paper-al-beam-motor.csv``) are synthetic logs of
``recipes/paper-al-beam.yaml`` written by ``fltune simulate``; every file written here holds the
same samples in another format, unit or layout (docs/identification.md, "Log formats"), so that
``tests/test_ident_log_formats.py`` can check that each one reads into the same arrays.

Run from the repository root: ``python recipes/logs/make-format-examples.py`` (the v7.3 file needs
h5py; without it that file is left as it is).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent


def _plain(name):
    from fltune.ident.logs import read_csv_columns
    head = (HERE / name).read_text().splitlines()[0].split(",")
    return read_csv_columns(HERE / name, required=tuple(head))


def _dc(x: float, fmt: str = "{!r}") -> str:
    """A number with a decimal comma."""
    return fmt.format(float(x)).replace(".", ",")


def scope_csv(ring):
    """';' separated, decimal commas, a metadata block, a units row, strain in microstrain."""
    lines = ["DAQ export;strain bench", "Device;bridge amplifier, channel 1",
             "Sample rate;1000 Hz", "Start;2026-12-16 10:42:07", "Comment;joint held, tip tap", "",
             "Time;Strain", "s;ue"]
    lines += [f"{_dc(t)};{_dc(e * 1e6)}" for t, e in zip(ring["time"], ring["strain"])]
    (HERE / "paper-al-beam-ringdown-scope.csv").write_text("\n".join(lines) + "\n")


def twincat_txt(ring):
    """Tab separated like a TwinCAT Scope export: time as integer ms (no unit), decimal commas."""
    ms = np.rint(ring["time"] * 1e3).astype(int)
    assert np.allclose(ms * 1e-3, ring["time"], rtol=0, atol=1e-12)
    lines = ["Name\tScope-ringdown", "File\tC:\\TwinCAT\\Scope\\ringdown.tcscope",
             "StartRecord\t134105533270000000", "", "Name\tMAIN.fStrain", "SampleTime[ms]\t1",
             "Data-Type\tREAL64", "", "Time\tMAIN.fStrain"]
    lines += [f"{k}\t{_dc(e)}" for k, e in zip(ms, ring["strain"])]
    (HERE / "paper-al-beam-ringdown-twincat.txt").write_text("\r\n".join(lines) + "\r\n")


def mat_files(ring, motor):
    from scipy.io import savemat
    t, e = ring["time"][:, None], ring["strain"][:, None]
    savemat(HERE / "paper-al-beam-ringdown-v5.mat", {"time": t, "strain": e},
            do_compression=False, oned_as="column")
    sig = {"values": e, "label": "strain", "dimensions": 1.0, "blockName": "bench/gauge"}
    savemat(HERE / "paper-al-beam-ringdown-v7.mat",
            {"strain_log": {"time": t, "signals": sig, "blockName": "bench/To Workspace"}},
            do_compression=True)
    m = np.column_stack([motor["time"], np.degrees(motor["angle"]), motor["torque"]])
    names = np.array([["time", "angle [deg]", "torque"]], dtype=object)
    savemat(HERE / "paper-al-beam-motor-v7.mat", {"log": m, "log_names": names},
            do_compression=True)


def mat73(ring):
    try:
        import h5py
    except ImportError:
        print("h5py missing: paper-al-beam-ringdown-v73.mat not written")
        return
    path = HERE / "paper-al-beam-ringdown-v73.mat"
    with h5py.File(path, "w", userblock_size=512) as f:
        for name, arr in (("time", ring["time"]), ("strain", ring["strain"])):
            d = f.create_dataset(name, data=np.asarray(arr, float)[None, :])   # MATLAB N x 1
            d.attrs["MATLAB_class"] = np.bytes_("double")
        c = f.create_dataset("comment", data=np.array([[ord(ch)] for ch in "tip tap"],
                                                      dtype=np.uint16).T)
        c.attrs["MATLAB_class"] = np.bytes_("char")
        c.attrs["MATLAB_int_decode"] = np.int32(2)
    text = "MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: Wed Dec 16 10:42:07 2026 HDF5 schema 1.00 ."
    head = text.ljust(116).encode("ascii") + b"\x00" * 8 + b"\x00\x02" + b"IM"
    with open(path, "r+b") as fh:
        fh.write(head.ljust(512, b"\x00"))


def motor_scope_csv(motor):
    """';' separated, decimal commas, metadata block, units in the header: deg and mNm."""
    lines = ["Export;drive trace", "Axis;joint 1", "Cycle time;1 ms", "",
             "t [s];pos [deg];tau [mNm]"]
    lines += [f"{_dc(t)};{_dc(math.degrees(a))};{_dc(q * 1e3)}"
              for t, a, q in zip(motor["time"], motor["angle"], motor["torque"])]
    (HERE / "paper-al-beam-motor-scope.csv").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    ring = _plain("paper-al-beam-ringdown.csv")
    motor = _plain("paper-al-beam-motor.csv")
    scope_csv(ring)
    twincat_txt(ring)
    mat_files(ring, motor)
    mat73(ring)
    motor_scope_csv(motor)
