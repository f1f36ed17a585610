"""The YADE balancing with and without the buried block balls (``sample.balance_skip_buried``).

Balances one built sample twice from the same positions -- every ball sent to YADE, then the
buried block balls left out (``srmyade.pack.shell``) -- for the same number of iterations, and
prints balls sent, balls left out, iterations, YADE wall time and peak memory, the largest
difference of the block centres and of the soil balls between the two runs (× the smallest
ball), and the ratios.

Usage::

    python benchmarks/bench_balance_buried.py SAMPLE_DIR --config CONFIG [--iterations N]
        [--depth D...] [--threads T]

``SAMPLE_DIR`` is a ``srmyade build`` output (``sample.npz``) and ``CONFIG`` the config it was
built with (its ``soil.protocol`` must be ``relaxed`` or ``paper``: a ``compacted`` balancing
needs the shrunk soil of the build). The balancing restarts from the built (balanced) sample,
so both runs cost the same number of iterations (``--iterations``, the rest check switched off).
"""
from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np

from srmyade.config import load_config
from srmyade.pack import load_sample
from srmyade.run.balance import balance_sample


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("sample", help="srmyade build output directory")
    ap.add_argument("--config", required=True, help="the config the sample was built with")
    ap.add_argument("--iterations", type=int, default=2000, help="balancing iterations of each run")
    ap.add_argument("--depth", type=float, nargs="+", default=[0.5],
                    help="sample.balance_buried_depth values to run (x the block's r_max)")
    ap.add_argument("--threads", type=int, default=1)
    a = ap.parse_args()
    cfg = load_config(a.config)
    if cfg.soil.protocol == "compacted":
        raise SystemExit("bench_balance_buried: a compacted sample's balancing starts from the shrunk "
                         "soil of its build; use a relaxed or paper sample")
    arrays = {k: np.asarray(v) for k, v in load_sample(a.sample).items()}
    cfg.sample.balance_max_iter = a.iterations
    cfg.sample.balance_unbalanced_force = 1e-12  # no early stop: equal iterations
    cfg.sample.balance_rest_displacement = 1e-12
    cfg.dst.threads = a.threads
    work = Path(tempfile.mkdtemp(prefix="bench_balance_buried_"))
    cases = [("all balls", False, None)] + [(f"buried left out, depth {d:g}", True, d) for d in a.depth]
    res = {}
    for name, skip, depth in cases:
        cfg.sample.balance_skip_buried = skip
        if depth is not None:
            cfg.sample.balance_buried_depth = depth
        res[name] = balance_sample(arrays, cfg, work / name.replace(" ", "_").replace(",", ""))
    ref_out, ref = res["all balls"]
    r_min = float(arrays["ball_radius"].min())
    soil = arrays["ball_owner"] < 0
    print("| run | balls sent | buried left out | iterations | YADE wall (s) | YADE peak RSS (MB) | "
          "wall ratio | RSS ratio | max block shift diff / r_min | max soil shift diff / r_min |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name, (out, s) in res.items():
        db = (np.linalg.norm(out["block_pos"] - ref_out["block_pos"], axis=1).max() / r_min
              if len(out["block_pos"]) else 0.0)
        ds = (np.linalg.norm(out["ball_pos"][soil] - ref_out["ball_pos"][soil], axis=1).max() / r_min
              if soil.any() else 0.0)
        print(f"| {name} | {s['n_balls']} | {s.get('n_balls_buried_skipped', 0)} | {s['iterations']} | "
              f"{s['wall_time_s']:.1f} | {s.get('peak_rss_mb', float('nan')):.0f} | "
              f"{s['wall_time_s'] / ref['wall_time_s']:.2f} | "
              f"{s.get('peak_rss_mb', np.nan) / ref.get('peak_rss_mb', np.nan):.2f} | {db:.3g} | {ds:.3g} |")


if __name__ == "__main__":
    main()
