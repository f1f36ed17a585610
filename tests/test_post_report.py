"""analyze() end to end on synthetic run directories: tables, figures, report.html, CLI."""
import base64
import math
import shutil
import subprocess
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from srmyade.cli import main
from srmyade.config import load_config
from srmyade.errors import InputError
from srmyade.post import analyze, synthetic_curve, write_synthetic_run

TRUE = {"fractured": (40.0, 30.0), "intact": (50.0, 34.0)}
PNG = b"\x89PNG\r\n\x1a\n"
FAST = load_config("paper", overrides={"post": {"dpi": 72}})  # smaller PNGs, same content


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    base = tmp_path_factory.mktemp("post")
    dirs = []
    for variant, (c, phi) in TRUE.items():
        for k, s in enumerate((100.0, 200.0, 300.0)):
            kw = {"band_mm": {1.5: 4.0, 4.0: 9.8, 12.0: 13.2}} if (variant, s) == ("fractured", 300.0) else {}
            if (variant, s) == ("intact", 200.0):
                kw["stop_at_mm"] = 7.0  # killed after its peak: still counts for the envelope
            dirs.append(write_synthetic_run(base / "runs", variant=variant, normal_stress_kpa=s,
                                            cohesion_kpa=c, friction_deg=phi, total_disp_mm=12.0,
                                            record_mm=0.1, seed=k, **kw))
    (base / "runs" / "broken").mkdir()
    dirs.append(base / "runs" / "broken")
    d = np.arange(0.0, 12.0, 0.2)
    rows = []
    for s in (100.0, 300.0):
        peak = 35.0 + s * math.tan(math.radians(31.0))
        tau, dv = synthetic_curve(d, peak_kpa=peak, peak_disp_mm=5.0, residual_kpa=0.8 * peak,
                                  softening_mm=4.0, contraction_mm=0.2, contraction_disp_mm=2.0,
                                  dilation_rate=0.01)
        rows.append(pd.DataFrame({"normal_stress_kpa": s, "shear_disp_mm": d, "shear_stress_kpa": tau,
                                  "vertical_disp_mm": dv}))
    lab = base / "lab.csv"
    pd.concat(rows).to_csv(lab, index=False)
    out = base / "report"
    return analyze(dirs, out, lab_csv=lab, cfg=FAST), out


def test_strength_csv_recovers_the_envelopes(result):
    res, out = result
    df = pd.read_csv(out / "strength.csv")
    for col in ("variant", "cohesion_kpa", "friction_angle_deg", "r2", "n_tests",
                "cohesion_ci_low_kpa", "friction_angle_ci_high_deg"):
        assert col in df.columns
    rows = df.set_index("variant")
    for variant, (c, phi) in TRUE.items():
        assert rows.loc[variant, "cohesion_kpa"] == pytest.approx(c, abs=1e-4)
        assert rows.loc[variant, "friction_angle_deg"] == pytest.approx(phi, abs=1e-4)
        assert rows.loc[variant, "n_tests"] == 3
    assert rows.loc["lab", "cohesion_kpa"] == pytest.approx(35.0, abs=1e-6)
    assert rows.loc["lab", "source"] == "lab"


def test_runs_bands_and_notes(result):
    res, out = result
    runs = pd.read_csv(out / "runs.csv").set_index("run")
    assert len(runs) == 6
    assert not runs.loc["intact_200kpa", "complete"]
    assert runs.loc["fractured_100kpa", "disp_B_mm"] == pytest.approx(4.0)
    assert runs.loc["fractured_100kpa", "disp_A_mm"] == pytest.approx(1.5)
    assert "broken" in " ".join(res["skipped"])
    assert any("intact_200kpa" in n and "incomplete" in n for n in res["notes"])
    bands = pd.read_csv(out / "bands.csv")
    assert list(bands["nearest_stage"]) == ["A", "B", "C"]
    np.testing.assert_allclose(bands["thickness_mm"], [4.0, 9.8, 13.2], atol=3.0)  # one diameter


class _Collect(HTMLParser):
    def __init__(self):
        super().__init__()
        self.imgs, self.links, self.tables, self.ids, self.text = [], [], 0, set(), []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "img":
            self.imgs.append(a.get("src", ""))
        if tag in ("a", "link", "script") and (a.get("href") or a.get("src")):
            self.links.append(a.get("href") or a.get("src"))
        if tag == "table":
            self.tables += 1
        if "id" in a:
            self.ids.add(a["id"])

    def handle_data(self, data):
        self.text.append(data)


def test_report_is_self_contained_and_complete(result):
    res, out = result
    page = _Collect()
    page.feed((out / "report.html").read_text(encoding="utf-8"))
    page.close()
    assert len(page.imgs) == len(res["figures"]) >= 7
    for src in page.imgs:
        assert src.startswith("data:image/png;base64,")
        assert base64.b64decode(src.split(",", 1)[1]).startswith(PNG)
    for path in res["figures"].values():
        assert Path(path).read_bytes().startswith(PNG)
    # only in-page links, and each points at a section that exists
    assert page.links and all(h.startswith("#") and h[1:] in page.ids for h in page.links)
    assert page.tables >= 5
    text = " ".join(page.text)
    for needle in ("synthetic0000000", "2023.02a", "fractured_300kpa", "intact_200kpa", "lab", "Δφ"):
        assert needle in text


def test_figures_cover_the_paper(result):
    res, _ = result
    assert {"fig16a", "fig16b", "fig16c", "fig17_fractured", "fig17_intact", "fig18_fractured",
            "fig19"} <= set(res["figures"])


def test_screenshot_in_headless_chromium(result, tmp_path):
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        pytest.skip("chromium not installed (apt-get install chromium)")
    _, out = result
    shot = tmp_path / "shot.png"
    subprocess.run([exe, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
                    "--window-size=1200,1600", f"--screenshot={shot}", (out / "report.html").as_uri()],
                   check=True, timeout=120, capture_output=True)
    import matplotlib.image as mpimg

    img = mpimg.imread(shot)
    assert img.shape[:2] == (1600, 1200)
    # a rendered page, not a blank one: dark text on light background and some colour
    grey = img[..., :3].mean(axis=2)
    assert (grey < 0.3).mean() > 0.005 and (grey > 0.9).mean() > 0.5
    assert np.ptp(img[..., :3], axis=2).max() > 0.3


def test_cli_analyze(result, tmp_path, capsys):
    res, _ = result
    src = Path(res["out_dir"]).parent / "runs"
    dirs = [str(p) for p in sorted(src.glob("fractured_*")) if "300" not in p.name]
    assert main(["analyze", *dirs, "--out", str(tmp_path / "cli")]) == 0
    printed = capsys.readouterr().out
    assert "fractured: c = 40.0 kPa, phi = 30.0 deg" in printed
    assert (tmp_path / "cli" / "report.html").is_file()
    assert main(["analyze", str(tmp_path / "missing"), "--out", str(tmp_path / "x")]) == 1
    assert "does not exist" in capsys.readouterr().err


def test_no_usable_run_is_an_error(tmp_path):
    (tmp_path / "r").mkdir()
    with pytest.raises(InputError, match="none of the 1 run directories"):
        analyze([tmp_path / "r"], tmp_path / "out")
    with pytest.raises(InputError, match="no run directories"):
        analyze([], tmp_path / "out")


def test_single_run_without_optional_files(tmp_path):
    run = write_synthetic_run(tmp_path / "runs", variant="soil", normal_stress_kpa=100.0, record_mm=0.25)
    (run / "cracks.csv").unlink()
    (run / "yade.log").unlink()
    res = analyze([run], tmp_path / "out", cfg=FAST)
    assert pd.read_csv(tmp_path / "out" / "strength.csv").empty
    assert any("soil: no Mohr-Coulomb fit" in n for n in res["notes"])
    assert res["bands"] == [] and "fig18_soil" not in res["figures"]
    assert res["runs"][0]["cracks_total"] == 200  # counts still come from the time series
    assert "band not measured" in (tmp_path / "out" / "report.html").read_text()


def test_estimate_cells_set_a_whole_run_against_its_estimate(tmp_path):
    """wall / estimate for a run that finished in one go; no ratio for a diverged or resumed
    run (its wall time is a part of the run), dashes without estimate.json."""
    import json
    from types import SimpleNamespace

    from srmyade.post.report import _estimate_cells

    (tmp_path / "estimate.json").write_text(json.dumps(
        {"consolidation_steps": 1000, "shear_steps": 4000, "wall_time_s": 80.0}))

    def run(**summary):
        return SimpleNamespace(run_dir=tmp_path, summary=summary)

    assert _estimate_cells(run(status="ok", resumed=0, wall_time_s=100.0)) == ["5000", "80", "1.25"]
    assert _estimate_cells(run(status="diverged", wall_time_s=3.0)) == ["5000", "80", "–"]
    assert _estimate_cells(run(status="ok", resumed=1, wall_time_s=30.0)) == ["5000", "80", "–"]
    (tmp_path / "estimate.json").unlink()
    assert _estimate_cells(run(status="ok", wall_time_s=100.0)) == ["–", "–", "–"]
