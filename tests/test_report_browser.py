"""The HTML report in a real browser (headless Chromium from Debian's `chromium` package).

The page must load without script errors, every image must decode, and a screenshot must not be
blank. Where Chromium is absent the test says so and skips (`.ci/run` installs it).
"""

import json
import re
import shutil
import subprocess

import numpy as np
import pytest

import tubdrum
from tubdrum.report import write_report

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser") or shutil.which("google-chrome")

CHECK = """
<script>
window.__errors = [];
window.addEventListener('error', e => window.__errors.push(String(e.message || e.type)), true);
window.addEventListener('load', () => {
  const imgs = Array.from(document.images);
  const bad = imgs.filter(i => !(i.complete && i.naturalWidth > 0)).map(i => i.alt);
  const out = document.createElement('pre');
  out.id = 'tubdrum-check';
  out.textContent = 'TUBDRUM-CHECK ' + JSON.stringify({images: imgs.length, bad: bad, errors: window.__errors});
  document.body.appendChild(out);
});
</script>
"""


def _chromium(*args, timeout=120):
    base = [CHROMIUM, "--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
            "--no-first-run", "--disable-extensions", "--hide-scrollbars"]
    return subprocess.run(base + list(args), capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    m = tubdrum.reference_machine().with_changes({"name": "<script>alert('x')</script> & machine"})
    out = tmp_path_factory.mktemp("report")
    page = write_report(m, out)
    return page


def test_report_is_self_contained_and_escaped(report):
    text = report.read_text()
    assert "<script>alert" not in text
    assert "&lt;script&gt;alert(&#x27;x&#x27;)&lt;/script&gt; &amp; machine" in text
    assert not re.search(r"""(src|href)=["']https?://""", text), "the report must not need the network"
    for section in ("Machine", "System matrices", "Modes", "Campbell", "Unbalance response", "Run-up", "audit"):
        assert section in text
    assert text.count("data:image/png;base64,") >= 5


def test_existing_report_not_overwritten(report):
    with pytest.raises(tubdrum.ArgumentError, match="exists"):
        write_report(tubdrum.reference_machine(), report.parent)


@pytest.mark.skipif(CHROMIUM is None, reason="Chromium not installed here (Debian package `chromium`); .ci/run installs it")
def test_report_in_chromium(report, tmp_path):
    checked = tmp_path / "checked.html"
    checked.write_text(report.read_text().replace("</body>", CHECK + "</body>"))
    res = _chromium("--virtual-time-budget=10000", "--dump-dom", checked.as_uri())
    m = re.search(r"TUBDRUM-CHECK (\{.*?\})", res.stdout)
    assert m, f"Chromium did not run the check script: rc={res.returncode} stderr={res.stderr[-2000:]}"
    info = json.loads(m.group(1).replace("&quot;", '"'))
    assert info["errors"] == [], info
    assert info["bad"] == [], f"images that did not decode: {info['bad']}"
    assert info["images"] >= 5
    shot = tmp_path / "shot.png"
    res = _chromium(f"--screenshot={shot}", "--window-size=1200,2400", report.as_uri())
    assert shot.exists(), res.stderr[-2000:]
    import matplotlib.image as mpimg

    img = mpimg.imread(shot)
    assert img.shape[0] > 100 and img.shape[1] > 100
    assert float(np.std(img[..., :3])) > 0.02, "the screenshot is blank"
