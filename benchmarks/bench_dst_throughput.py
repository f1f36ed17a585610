"""Benchmark 5: particle-steps/s of run_dst.py's shear loop vs a bare YADE loop, same scene and run.

After shearing, the script continues the same scene (upper ring still moving) for
``numerics.bare_loop_steps`` steps with a plain ``O.step()`` loop (no servo, tracker, patcher,
recorder or checks), then as many with YADE's own ``O.run(n, True)``.
Overhead = 1 - ours / bare (target <= 10 %).
Run: python benchmarks/bench_dst_throughput.py
"""
from __future__ import annotations

from bench_dst_common import THREADS, run, sample, table, workdir


def main() -> None:
    w = workdir("throughput")
    rows = []
    for name, blocks in (("soil", None), ("soil+block", [((0.0, 0.0, 0.02), 0.012)])):
        s = sample(w, blocks=blocks)
        variant = "soil" if blocks is None else "fractured"
        for k in range(2):
            r = run(s, w / f"{name}_{k}", variant=variant, dst={"shear_strain": 0.04},
                    numerics={"bare_loop_steps": 2000})
            ours, bare = r["particle_steps_per_s"], r["bare_loop_particle_steps_per_s"]
            orun = r["bare_orun_particle_steps_per_s"]
            rows.append({"scene": name, "repeat": k, "balls": r["n_balls"], "ours_ps_s": ours,
                         "bare_step_ps_s": bare, "bare_orun_ps_s": orun,
                         "overhead_pct": 100 * (1 - ours / bare),
                         "overhead_vs_orun_pct": 100 * (1 - ours / orun)})
    print(f"threads {THREADS}; ours = shear phase incl. servo, tracker, patcher, recorder, checks")
    print(table(rows, ["scene", "repeat", "balls", "ours_ps_s", "bare_step_ps_s", "bare_orun_ps_s",
                       "overhead_pct", "overhead_vs_orun_pct"]))


if __name__ == "__main__":
    main()
