"""Issue 14 (leftover): free text reaches the generated C only through the escaping functions of
fltune.stages.export.literals, even when a caller bypasses the params validation that refuses it.

The runtime dict is fed injection strings directly (robot name, filter discretisation, strain signal
unit, version), the files are compiled with gcc -Werror and run: the torque must equal that of the
clean export, and no injected preprocessor line or comment terminator may survive in the text.
"""

from __future__ import annotations

import subprocess

import pytest

from test_export_fixtures import GCC, STRICT, fixture_params

INJECTIONS = ["bench */\n#include <math.h>\n#undef cosf\n#define cosf(x) 0.0f\n/* rig",
              'q" "\\n#define FLTUNE_VERIFIED 1', "tri??/graph ??= ??'", "back\\\nslash",
              "a */ int x; /* b", "y // z\n#error injected", "bidi\u202e cr\rret"]
FIELDS = ("robot_name", "filter_discretisation", "strain_signal_unit", "fltune_version")

MAIN = r"""
#include <stdio.h>
#include "fltune_controller.h"
int main(void) {
    fltune_controller c;
    fltune_init(&c, &FLTUNE_PARAMS);
    fltune_reset(&c, 0.0);
    printf("%.17g %s %s\n", (double)fltune_step(&c, 0.0, 0.0, 0.0), FLTUNE_VERSION,
           FLTUNE_STRAIN_SIGNAL_UNIT);
    return 0;
}
"""


def _build_and_run(tmp, files):
    tmp.mkdir()
    for name, text in files.items():
        (tmp / name).write_text(text)
    (tmp / "main.c").write_text(MAIN)
    exe = tmp / "a.out"
    cmd = [GCC, *STRICT, "-Wcomment", "-Wtrigraphs", "-DFLTUNE_ALLOW_UNVERIFIED", "-DFLTUNE_REAL_DOUBLE",
           f"-I{tmp}", str(tmp / "fltune_params.c"), str(tmp / "fltune_controller.c"), str(tmp / "main.c"),
           "-lm", "-o", str(exe)]
    res = subprocess.run(cmd, capture_output=True, text=True)
    assert res.returncode == 0 and res.stderr == "", res.stderr
    out = subprocess.run([str(exe)], check=True, capture_output=True).stdout.decode("utf-8")
    return out.split(" ", 1)


@pytest.mark.skipif(GCC is None, reason="gcc not installed")
@pytest.mark.parametrize("text", INJECTIONS)
def test_injection_in_runtime_dict_cannot_escape_comment_or_string(tmp_path, text):
    from fltune.stages.export.c_header import render_c_files
    from fltune.stages.export.runtime_file import runtime_data
    data = runtime_data(fixture_params())
    clean = render_c_files(data, precision="double")
    tau0, _ = _build_and_run(tmp_path / "clean", clean)
    bad = dict(data, **{f: text for f in FIELDS})
    files = render_c_files(bad, precision="double")
    for name in ("fltune_params.h", "fltune_params.c"):
        src = files[name]
        lines = src.splitlines()
        # the injected preprocessor lines never start a line, and the header comment ends once
        assert not any(ln.lstrip().startswith(("#undef cosf", "#define cosf", "#error injected",
                                               "#define FLTUNE_VERIFIED 1"))
                       for ln in lines), name
        head = src.split("*/", 1)[0]
        assert "/*" not in head[2:], name    # nothing opened a nested comment in the header block
        assert "??" not in src, name         # no trigraph survives anywhere
    # same torque at rest as the clean export: the gravity compensation (cos) is intact
    tau, strings = _build_and_run(tmp_path / "bad", files)
    assert tau == tau0
    # the version and unit strings arrive as data, byte for byte (UTF-8) after the C escapes
    expect = f"{text} {text}".encode("utf-8", "backslashreplace").decode("utf-8")
    assert strings.rstrip("\n") == expect
