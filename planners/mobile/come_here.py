"""The course's framing problem: "design a robot that comes to you when you say *Come Here*".

An apartment (three rooms, doors, furniture), a differential-drive base in the living room and a person
in the bedroom. Several planners plan to a stop 0.7 m in front of the person; the max-clearance plan is
executed by the pure-pursuit + polar controller on the odometry estimate with wheel-slip noise; the
covariance is propagated along the way; both the plans and the executed (true) motion are checked by FCL;
``come_here_figure`` draws it all in one PNG.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ...robots.mobile import differential_drive
from ..result import Result
from .control import Simulation, track_path
from .problem import MobilePlanProblem
from .registered import mobile_planner
from .validate import validate_se2_path
from .world import PolygonWorld, box_obstacle, disc_obstacle

PERSON = np.array([10.3, 6.3])
PERSON_RADIUS = 0.25
DEFAULT_PLANNERS = ("mobile.visibility", "mobile.voronoi", "mobile.wavefront", "mobile.trapezoidal",
                    "mobile.bug2")


def indoor_walls() -> list[tuple[tuple[float, float], tuple[float, float]]]:
    """Interior walls as (centre, size) boxes (m): doors are the gaps between them."""
    t = 0.1
    return [
        ((6.0, 1.5), (t, 3.0)),      # living room | the rest, door at y 3.0–5.0
        ((6.0, 6.5), (t, 3.0)),
        ((7.0, 4.5), (2.0, t)),      # hall | bedroom, door at x 8.0–9.0
        ((10.5, 4.5), (3.0, t)),
    ]


def indoor_map() -> PolygonWorld:
    """The 12 m × 8 m apartment: walls, a sofa, a table, a bed, and the person (a disc)."""
    obstacles = [box_obstacle(c, s) for c, s in indoor_walls()]
    obstacles += [box_obstacle((2.0, 6.8), (2.0, 0.8)),            # sofa
                  box_obstacle((3.0, 3.5), (1.2, 1.2), 0.4),       # table
                  box_obstacle((10.8, 7.3), (2.0, 1.2)),           # bed
                  box_obstacle((9.5, 1.2), (1.0, 1.0))]            # cupboard
    obstacles.append(disc_obstacle(tuple(PERSON), PERSON_RADIUS, 32))
    return PolygonWorld((0.0, 0.0, 12.0, 8.0), tuple(obstacles))


def come_here_problem() -> MobilePlanProblem:
    """Start in the living room; goal: 0.7 m left of the person, facing them."""
    base = differential_drive()
    goal = np.array([PERSON[0] - 0.7, PERSON[1], 0.0])
    return MobilePlanProblem(indoor_map(), np.array([1.0, 1.0, 0.0]), goal, base.footprint, base=base,
                             name="come_here")


@dataclass
class ComeHereOutcome:
    results: dict[str, Result]
    executed_by: str
    simulation: Simulation
    executed_valid: bool
    arrival_error_m: float
    arrival_sigma_m: tuple[float, float]
    extras: dict = field(default_factory=dict)


def run_come_here(planners: tuple[str, ...] = DEFAULT_PLANNERS, seed: int = 0, kr: float = 1e-6,
                  kl: float = 1e-6, time_limit: float = 5.0) -> ComeHereOutcome:
    """Plan with every planner, execute the plan with the largest clearance, and report the arrival.

    ``kr``, ``kl``: wheel-slip variance per metre of travel (m), Siegwart's error model.
    """
    problem = come_here_problem()
    results = {pid: mobile_planner(pid).solve(problem, None, seed, time_limit) for pid in planners}
    solved = {k: r for k, r in results.items() if r.solved}
    if not solved:
        raise RuntimeError("no planner solved the Come Here problem: "
                           + "; ".join(f"{k}: {r.message}" for k, r in results.items()))
    best = max(solved, key=lambda k: solved[k].validation.min_clearance_m)
    path = solved[best].solution["path"]
    sim = track_path(problem.base, path[:, :2], problem.start, problem.goal, kr=kr, kl=kl, seed=seed)
    executed = validate_se2_path(problem.world, problem.footprint, sim.true[::5])
    cov = sim.cov[-1][:2, :2]
    sig = tuple(float(v) for v in np.sqrt(np.linalg.eigvalsh(cov))[::-1])
    err = float(np.linalg.norm(sim.true[-1, :2] - problem.goal[:2]))
    return ComeHereOutcome(results, best, sim, executed.valid, err, sig,
                           {"executed_validation": executed, "reached": sim.reached})


def come_here_figure(outcome: ComeHereOutcome, path: str | Path) -> Path:
    """Write one PNG: map, grown obstacles, every plan, the executed motion, odometry ellipses, arrival."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .plotting import draw_ellipse, draw_footprint, draw_world

    problem = come_here_problem()
    fig, ax = plt.subplots(figsize=(12, 8.5))
    draw_world(ax, problem.world, problem.world.inflated(problem.inflation))
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, (pid, r) in enumerate(outcome.results.items()):
        if r.solved:
            p = r.solution["path"]
            ax.plot(p[:, 0], p[:, 1], "-", color=colors[k % len(colors)], lw=1.2,
                    label=f"{pid} ({r.stats['path_length_m']:.1f} m, clr {r.validation.min_clearance_m:.2f} m)")
    sim = outcome.simulation
    ax.plot(sim.true[:, 0], sim.true[:, 1], "k-", lw=2.0, label=f"executed ({outcome.executed_by}), true")
    ax.plot(sim.estimate[:, 0], sim.estimate[:, 1], "k--", lw=1.0, label="odometry estimate")
    for i in np.linspace(0, len(sim.t) - 1, 12).astype(int)[1:]:
        draw_ellipse(ax, sim.estimate[i, :2], sim.cov[i][:2, :2], 2.0, color="tab:purple", lw=0.8)
    draw_ellipse(ax, sim.estimate[-1, :2], sim.cov[-1][:2, :2], 2.0, color="tab:red", lw=2.0)
    draw_footprint(ax, problem.footprint, problem.start, color="tab:green", lw=1.5)
    draw_footprint(ax, problem.footprint, sim.true[-1], color="tab:red", lw=1.5)
    ax.plot(*PERSON, "o", ms=14, color="tab:orange")
    ax.annotate('"Come here!"', PERSON + [0.3, 0.3], fontsize=12)
    ax.set_title(f"Come Here: arrival error {outcome.arrival_error_m * 100:.1f} cm, 2σ ellipse "
                 f"{2 * outcome.arrival_sigma_m[0] * 100:.1f} × {2 * outcome.arrival_sigma_m[1] * 100:.1f} cm, "
                 f"executed motion FCL-valid: {outcome.executed_valid}")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    out = Path(path)
    fig.savefig(out, dpi=100, bbox_inches="tight")
    plt.close(fig)
    return out


def main(argv: list[str] | None = None) -> None:
    """``python -m motionkit.planners.mobile.come_here OUT.png [--seed N]``: run the scenario, write the figure."""
    import argparse

    ap = argparse.ArgumentParser(description=main.__doc__)
    ap.add_argument("out", help="PNG file to write")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    outcome = run_come_here(seed=args.seed)
    come_here_figure(outcome, args.out)
    for pid, r in outcome.results.items():
        clear = r.validation.min_clearance_m if r.validation else float("nan")
        print(f"{pid:<22} {r.status.value:<8} length {r.stats.get('path_length_m', float('nan')):6.2f} m  "
              f"clearance {clear:.3f} m  {r.solve_time_s * 1e3:7.1f} ms")
    print(f"executed {outcome.executed_by}: FCL-valid {outcome.executed_valid}, arrival error "
          f"{outcome.arrival_error_m * 100:.1f} cm, 1-sigma axes {outcome.arrival_sigma_m[0] * 100:.1f} x "
          f"{outcome.arrival_sigma_m[1] * 100:.1f} cm -> {args.out}")


if __name__ == "__main__":
    main()
