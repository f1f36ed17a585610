"""``report.html``: one self-contained page (figures embedded as base64 PNG data URIs)."""
from __future__ import annotations

import base64
import datetime as _dt
import html
import json
from pathlib import Path

from srmyade.provenance import software_versions

__all__ = ["write_report", "png_data_uri"]

_CSS = """
body{font-family:system-ui,-apple-system,'Segoe UI',Roboto,sans-serif;margin:0;color:#1d232a;
background:#f5f6f8;line-height:1.45}
main{max-width:1200px;margin:0 auto;padding:24px 32px 60px;background:#fff;min-height:100vh}
h1{font-size:1.7em;margin:0 0 4px}h2{margin-top:2.2em;border-bottom:2px solid #d6dbe1;padding-bottom:4px}
.meta{color:#5b6570;font-size:.92em}
table{border-collapse:collapse;margin:10px 0 18px;font-size:.88em}
th,td{border:1px solid #d6dbe1;padding:4px 9px;text-align:right;white-space:nowrap}
th{background:#eef1f5;text-align:center}td.l,th.l{text-align:left}
tr:nth-child(even) td{background:#fafbfc}
.bad td{background:#fff4e5 !important}
.notes{background:#fff8e1;border-left:4px solid #f0b400;padding:8px 16px;font-size:.9em}
figure{margin:18px 0 28px}figure img{max-width:100%;border:1px solid #e1e5ea}
figcaption{font-size:.9em;color:#3c4650;margin-top:4px}
details{margin:4px 0 10px}summary{cursor:pointer;color:#1f5fa8}
pre{background:#f3f4f6;padding:8px;overflow-x:auto;font-size:.8em}
.toc a{margin-right:14px}
"""

_CAPTIONS = {
    "fig16a": "Shear stress against shear displacement for every normal stress (analogue of Fig. 16a)"
              "; lab curves dashed where given.",
    "fig16b": "Vertical against shear displacement, contraction negative (Fig. 16b; the paper's text "
              "calls it Fig. 19b).",
    "fig16c": "Cumulative meso-cracks (bond breaks) against shear displacement, tensile solid, shear "
              "dotted (Fig. 16c).",
    "fig17": "Stages of the test at the highest normal stress: O-A compaction (to maximum contraction),"
             " A-B yield (to the peak), B-C failure (Fig. 17).",
    "fig18": "Rotation of the mid-section particles about the axis normal to the section (clockwise "
             "positive) at the snapshots nearest A, B and C, with the band edges and meso-cracks of "
             "the slab; right: fraction of rotated balls per height bin (Fig. 18).",
    "fig19": "Peak shear stress against normal stress and the Mohr-Coulomb envelope of each variant "
             "(Fig. 19); hollow markers: runs that stopped early; large hollow markers with a dot: "
             "runs whose τ was still rising at the end of the test (peak_at_end in summary.json), "
             "so the value plotted and fitted is the end value, a lower bound of the peak.",
}


def png_data_uri(path: str | Path) -> str:
    """``data:image/png;base64,...`` of a PNG file."""
    return "data:image/png;base64," + base64.b64encode(Path(path).read_bytes()).decode("ascii")


def _fmt(v, nd: int = 2) -> str:
    if v is None:
        return "–"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        if v != v:
            return "–"
        return f"{v:.{nd}f}"
    return html.escape(str(v))


def _table(headers: list[str], rows: list[list], *, left: int = 1, bad_rows: set[int] = frozenset()) -> str:
    th = "".join(f"<th{' class=l' if i < left else ''}>{html.escape(h)}</th>" for i, h in enumerate(headers))
    body = []
    for k, row in enumerate(rows):
        tds = "".join(f"<td{' class=l' if i < left else ''}>{c}</td>" for i, c in enumerate(row))
        body.append(f"<tr{' class=bad' if k in bad_rows else ''}>{tds}</tr>")
    return f"<table><thead><tr>{th}</tr></thead><tbody>{''.join(body)}</tbody></table>"


def _ci(lo, hi, nd=1) -> str:
    return "–" if lo is None else f"[{lo:.{nd}f}, {hi:.{nd}f}]"


def _strength_section(strength: list[dict], cfg) -> str:
    if not strength:
        return "<p>No variant has tests at two or more normal stresses: no envelope fitted.</p>"
    conf = int(round(100 * strength[0]["confidence"]))
    rows = [[_fmt(s["variant"]), _fmt(s["source"]), _fmt(s["cohesion_kpa"], 1),
             _ci(s["cohesion_ci_low_kpa"], s["cohesion_ci_high_kpa"]), _fmt(s["friction_angle_deg"], 1),
             _ci(s["friction_angle_ci_low_deg"], s["friction_angle_ci_high_deg"]), _fmt(s["r2"], 4),
             _fmt(s["n_tests"]), _fmt(s.get("n_peak_at_end", 0))] for s in strength]
    p = cfg.paper
    return (_table(["variant", "source", "c (kPa)", f"c {conf} % CI", "φ (°)", f"φ {conf} % CI", "r²",
                    "tests", "end values"], rows, left=2)
            + "<p class=meta><b>end values</b>: tests whose τ was still rising at the end (no peak "
              "within the test): the fit used their end values, so c and φ are lower bounds.</p>"
            + f"<p class=meta>τ_peak = c + σ tan φ by least squares; intervals from the t-distribution "
              f"(3 or more tests). Paper reference, soil only: DEM c = {p.soil_dem_cohesion_kpa} kPa, "
              f"φ = {p.soil_dem_friction_deg}°; lab c = {p.soil_lab_cohesion_kpa} kPa, "
              f"φ = {p.soil_lab_friction_deg}°.</p>")


def _comparison_section(metrics: list[dict], strength: list[dict]) -> str:
    variants = list(dict.fromkeys(m["variant"] for m in metrics))
    if len(variants) < 2:
        return "<p>One variant only: nothing to compare.</p>"
    ref = "fractured" if "fractured" in variants else variants[0]
    stresses = sorted({m["normal_stress_kpa"] for m in metrics})
    peak = {(m["variant"], m["normal_stress_kpa"]): m["peak_shear_stress_kpa"] for m in metrics}
    rows = []
    for s in stresses:
        row = [f"{s:g}"]
        for v in variants:
            p = peak.get((v, s))
            r = peak.get((ref, s))
            if p is None:
                row.append("–")
            elif v != ref and r:
                row.append(f"{p:.1f} <span class=meta>(×{p / r:.2f})</span>")
            else:
                row.append(f"{p:.1f}")
        rows.append(row)
    out = ("<p>Peak shear stress (kPa) per normal stress; in brackets the ratio to the "
           f"<b>{html.escape(ref)}</b> variant.</p>"
           + _table(["σ (kPa)"] + variants, rows))
    fits = {s["variant"]: s for s in strength if s["source"] == "dem"}
    if ref in fits and len(fits) > 1:
        r = fits[ref]
        rows = [[_fmt(v), f"{f['cohesion_kpa'] - r['cohesion_kpa']:+.1f}",
                 f"{f['friction_angle_deg'] - r['friction_angle_deg']:+.1f}"]
                for v, f in fits.items() if v != ref]
        out += (f"<p>Strength parameters relative to <b>{html.escape(ref)}</b> (the paper found "
                "unbreakable and unfractured blocks raise φ and lower c).</p>"
                + _table(["variant", "Δc (kPa)", "Δφ (°)"], rows))
    return out


def _runs_section(metrics: list[dict]) -> str:
    rows, bad = [], set()
    for k, m in enumerate(metrics):
        if not m["complete"]:
            bad.add(k)
        rows.append([_fmt(m["run"]), _fmt(m["variant"]), f"{m['normal_stress_kpa']:g}", _fmt(m["status"]),
                     _fmt(m["peak_shear_stress_kpa"], 1) + (" *" if m["peak_at_end"] else ""),
                     _fmt(m["shear_disp_at_peak_mm"]), _fmt(m["residual_shear_stress_kpa"], 1),
                     _fmt(m["max_contraction_mm"], 3), _fmt(m["final_vertical_disp_mm"], 3),
                     _fmt(m["disp_A_mm"]), _fmt(m["disp_B_mm"]), _fmt(m["disp_C_mm"]),
                     _fmt(m["cracks_tensile"]), _fmt(m["cracks_shear"]),
                     _fmt(m["normal_stress_dev_pct"], 1)])
    return (_table(["run", "variant", "σ (kPa)", "status", "τ peak (kPa)", "δ peak (mm)",
                    "τ residual (kPa)", "max contraction (mm)", "final δv (mm)", "δ at A (mm)",
                    "δ at B (mm)", "δ at C (mm)", "tensile cracks", "shear cracks", "σ dev. (%)"],
                   rows, left=2, bad_rows=bad)
            + "<p class=meta>Shaded: run stopped early (see notes). * no peak: τ still rising at the "
              "end of the test (maximum in the last 5 % of the shear; the value is the end value). "
              "Residual = mean τ over the last part of the displacement; δv: contraction "
              "negative, dilation positive; σ dev.: largest departure of the normal stress from its "
              "target while shearing.</p>")


def _bands_section(bands: list[dict], cfg) -> str:
    if not bands:
        return ("<p>No rotation snapshots (<code>rotations/rot_*.csv</code>) in the runs: band not "
                "measured. Set <code>dst.rotation_snapshots_mm</code> to record them.</p>")
    rows = [[_fmt(b["run"]), f"{b['shear_disp_mm']:.2f}", _fmt(b["nearest_stage"]),
             _fmt(b["thickness_mm"], 1), _fmt(b["z_low_mm"], 1), _fmt(b["z_high_mm"], 1),
             _fmt(b["threshold_rad"], 4), _fmt(b["bin_mm"], 2), _fmt(b["n_balls"])] for b in bands]
    lo, hi = cfg.paper.band_thickness_mm
    return (_table(["run", "δ (mm)", "nearest stage", "thickness (mm)", "z low (mm)", "z high (mm)",
                    "threshold (rad)", "bin (mm)", "balls"], rows)
            + f"<p class=meta>A ball is rotated when |θy| exceeds {cfg.post.band_median_factor:g} × the "
              "median |θy| of the section; the band is the contiguous run of height bins around the "
              f"ring split where most balls are rotated. Paper (500 kPa, fractured): {lo} mm at B, "
              f"{hi} mm at C.</p>")


def _provenance_section(runs, metrics) -> str:
    rows, details = [], []
    for r, m in zip(runs, metrics):
        p = r.provenance
        vers = p.get("versions", {}) if isinstance(p.get("versions"), dict) else {}
        rows.append([_fmt(r.name), _fmt(r.status), _fmt(p.get("config_hash")), _fmt(p.get("created_utc")),
                     _fmt(p.get("seed")), _fmt(vers.get("srmyade")), _fmt(vers.get("yade", p.get("yade_version"))),
                     _fmt(r.summary.get("steps")), _fmt(r.summary.get("wall_time_s"), 0),
                     *_estimate_cells(r)])
        body = html.escape(json.dumps({"provenance": p, "summary": r.summary}, indent=2, default=str))
        notes = "".join(f"<li>{html.escape(n)}</li>" for n in m["notes"]) or "<li>none</li>"
        log = f"<pre>{html.escape(r.log_tail)}</pre>" if r.log_tail else ""
        details.append(f"<details><summary>{html.escape(r.name)}: notes, versions, summary, log tail"
                       f"</summary><ul>{notes}</ul><pre>{body}</pre>{log}</details>")
    return (_table(["run", "status", "config hash", "created (UTC)", "seed", "srmyade", "yade", "steps",
                    "wall time (s)", "estimated steps", "estimated (s)", "wall / estimate"], rows,
                   left=2)
            + "<p class=meta>Estimated: <code>estimate.json</code>, written when the run was exported "
              "(balls × steps / the throughput of docs/benchmarks.md, before the run).</p>"
            + "".join(details))


def _estimate_cells(r) -> list[str]:
    """Estimated steps and wall time of a run (its ``estimate.json``) and the measured wall time
    over the estimate; dashes for a run exported without one, and no ratio for a run that did
    not finish in one go (diverged, stopped, timed, resumed: its wall time is a part of the run)."""
    from srmyade.run.estimate import read_estimate

    est = read_estimate(r.run_dir)
    if est is None:
        return ["–", "–", "–"]
    steps = int(est.get("consolidation_steps", 0)) + int(est.get("shear_steps", 0))
    wall = r.summary.get("wall_time_s")
    whole = r.summary.get("status") == "ok" and not r.summary.get("resumed")
    ratio = wall / est["wall_time_s"] if whole and wall and est["wall_time_s"] else None
    return [_fmt(steps), _fmt(est["wall_time_s"], 0), _fmt(ratio, 2) if ratio else "–"]


def _sample_state_html(runs) -> str:
    """One line per distinct sample state of the runs (``spec.json`` ``sample_stats.sample_state``:
    the soil protocol, porosity under both definitions and the locked-in stress; docs/pack.md §7)."""
    states = []
    for r in runs:
        st = (r.spec.get("sample_stats") or {}).get("sample_state")
        if st and st not in states:
            states.append(st)
    if not states:
        return ""

    def num(v, fmt):
        return "n/a" if v is None else format(v, fmt)

    items = [f"protocol <b>{html.escape(str(st.get('soil_protocol') or 'relaxed (older build)'))}</b>, "
             f"porosity {num(st.get('porosity'), '.3f')} (paper's definition, ball volumes: "
             f"{num(st.get('porosity_paper'), '.3f')}), locked-in mean stress "
             f"{num(st.get('locked_in_mean_stress_kpa'), '.1f')} kPa" for st in states]
    return ("<p class=meta><b>Sample</b>: " + "; ".join(items) + " (docs/pack.md §7: a "
            "sample's density and locked-in stress control φ and the dilation).</p>")


def write_report(path, *, runs, metrics, strength, bands, figures, notes, cfg, lab_csv=None) -> Path:
    """Write ``report.html`` (no external files: every figure is a data URI).

    Parameters
    ----------
    path : path of the HTML file
    runs : list of RunData
    metrics : list of per-run metric dicts (:func:`~srmyade.post.stages.run_metrics`)
    strength, bands : rows of strength.csv and bands.csv
    figures : dict name -> PNG path
    notes : list of str shown in a box at the top
    cfg : Config (paper references, post settings, the analysis provenance)
    lab_csv : str, optional, named in the header

    Returns
    -------
    Path
    """
    from srmyade import __version__
    from srmyade.config import config_hash

    path = Path(path)
    now = _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")
    n_ok = sum(1 for r in runs if r.complete)
    figs = []
    for name, fpath in figures.items():
        key = name.split("_")[0]
        extra = name[len(key) + 1:]
        cap = _CAPTIONS.get(key, "") + (f" Variant: <b>{html.escape(extra)}</b>." if extra else "")
        figs.append(f"<figure id='{html.escape(name)}'><img alt='{html.escape(name)}' "
                    f"src='{png_data_uri(fpath)}'><figcaption><b>{html.escape(Path(fpath).name)}</b> — "
                    f"{cap}</figcaption></figure>")
    notes_html = ("<div class=notes><b>Notes</b><ul>" + "".join(f"<li>{html.escape(n)}</li>" for n in notes)
                  + "</ul></div>") if notes else ""
    versions = html.escape(json.dumps(software_versions(), indent=2))
    profiles = sorted({str(r.spec.get("materials_profile", "unknown (spec_version 1)")) for r in runs})
    profile_html = (f"<p class=meta><b>Materials profile: {html.escape(', '.join(profiles))}</b>"
                    + (" — the paper's Table 3/4 PFC numbers mapped to YADE's contact laws, <b>not "
                       "calibrated</b> for them (Section 4.3 calibration: docs/yade.md): strengths are "
                       "comparable between variants, not with the paper's.</p>"
                       if profiles == ["table3"] else
                       " — block bonds calibrated on the 64 mm block crushing test, soil on the soil-only "
                       "DST where the label names a soil file, Table 3 otherwise (docs/calibration.md).</p>"
                       if all(p.startswith("calibrated") for p in profiles) else
                       " — <b>runs with different materials profiles are mixed</b>.</p>"))
    state_html = _sample_state_html(runs)
    doc = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>srmyade direct shear report</title><style>{_CSS}</style></head>
<body><main>
<h1>Direct shear tests of the soil-rock mixture</h1>
<p class=meta>srmyade {html.escape(__version__)} · analysed {now} · {len(runs)} run(s), {n_ok} complete ·
analysis config hash {config_hash(cfg)}{' · lab data: ' + html.escape(lab_csv) if lab_csv else ''} ·
after Zhang, Hu, Boldini et al., Computers and Geotechnics 2021, Sections 5.1–5.3</p>
{profile_html}
{state_html}
<p class="toc"><a href="#strength">Strength</a><a href="#compare">Variants</a><a href="#figures">Figures</a>
<a href="#runs">Runs</a><a href="#band">Band</a><a href="#provenance">Provenance</a></p>
{notes_html}
<h2 id="strength">Shear strength (Mohr-Coulomb)</h2>
{_strength_section(strength, cfg)}
<h2 id="compare">Comparison of variants</h2>
{_comparison_section(metrics, strength)}
<h2 id="figures">Figures</h2>
{''.join(figs)}
<h2 id="runs">Runs</h2>
{_runs_section(metrics)}
<h2 id="band">Localisation band</h2>
{_bands_section(bands, cfg)}
<h2 id="provenance">Provenance</h2>
{_provenance_section(runs, metrics)}
<details><summary>software versions of this analysis</summary><pre>{versions}</pre></details>
</main></body></html>
"""
    path.write_text(doc, encoding="utf-8")
    return path
