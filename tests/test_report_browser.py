"""The verify report as a browser shows it: rendered in headless Chromium, not blank, every image loaded.

The report is a self-contained HTML page (images as data URIs). A browser is the independent judge of
whether it displays: Chromium decodes every ``<img>`` and lays the page out. The test injects a small
script into a copy of the report that writes the number of images and of images that failed to decode
(``naturalWidth == 0``) into the document title, reads it back with ``--dump-dom``, and takes a
screenshot whose pixels must not be uniform. Skipped cleanly where Chromium is not installed
(``.ci/run`` installs Debian's ``chromium``). Budget: ~20 s (one short verify, two browser runs).
"""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

import fltune
from fltune.cli.main import main
from fltune.fileio import atomic_write_text, dump_yaml

RECIPE = Path(fltune.__file__).parent / "recipes" / "paper-al-beam.yaml"


def _chromium() -> str | None:
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


CHROMIUM = _chromium()
pytestmark = pytest.mark.skipif(CHROMIUM is None, reason="Chromium is not installed")

FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--hide-scrollbars", "--virtual-time-budget=5000"]

PROBE = """<script>
window.addEventListener('load', function () {
  var imgs = Array.prototype.slice.call(document.images);
  var broken = imgs.filter(function (i) { return !i.complete || i.naturalWidth === 0; }).length;
  document.title = 'IMAGES ' + imgs.length + ' BROKEN ' + broken;
});
</script>"""


def _browser(args: list[str], tmp: Path) -> subprocess.CompletedProcess:
    profile = tmp / "profile"
    profile.mkdir(exist_ok=True)
    return subprocess.run([CHROMIUM, *FLAGS, f"--user-data-dir={profile}", *args],
                          capture_output=True, text=True, timeout=90)


@pytest.fixture(scope="module")
def report(tmp_path_factory) -> Path:
    from fltune.stages.design import design_parameters
    from fltune.model import build_model
    from fltune.robot import load_robot
    tmp = tmp_path_factory.mktemp("report")
    params = design_parameters(build_model(load_robot(RECIPE)), payload_points=2, circle=False)
    pfile = tmp / "params.yaml"
    atomic_write_text(pfile, dump_yaml(params))
    out = tmp / "rep"
    r = CliRunner().invoke(main, ["verify", str(pfile), "--scenario", "free_motion", "--time-scale", "0.3",
                                  "--report", str(out)], catch_exceptions=False)
    assert r.exit_code in (0, 1), r.output
    html = out / "report.html"
    assert html.is_file()
    return html


def test_every_image_loads_in_chromium(report, tmp_path):
    html = report.read_text(encoding="utf-8")
    n_img_tags = len(re.findall(r"<img\b", html))
    assert n_img_tags >= 1
    probe = tmp_path / "probe.html"
    probe.write_text(html.replace("</body>", PROBE + "</body>") if "</body>" in html else html + PROBE,
                     encoding="utf-8")
    r = _browser(["--dump-dom", probe.as_uri()], tmp_path)
    m = re.search(r"<title>IMAGES (\d+) BROKEN (\d+)</title>", r.stdout)
    assert m, f"the probe did not run: {r.stdout[:300]!r} {r.stderr[-300:]!r}"
    assert int(m.group(1)) == n_img_tags
    assert int(m.group(2)) == 0


def test_screenshot_is_not_blank(report, tmp_path):
    import matplotlib.image as mpimg
    shot = tmp_path / "shot.png"
    _browser([f"--screenshot={shot}", "--window-size=1200,1600", report.as_uri()], tmp_path)
    assert shot.is_file() and shot.stat().st_size > 0
    img = np.asarray(mpimg.imread(shot))[..., :3]
    # a blank page is one colour; a rendered report has text and plots: many distinct grey levels
    assert img.std() > 0.02
    assert len(np.unique((img.mean(axis=2) * 255).astype(int))) > 20
