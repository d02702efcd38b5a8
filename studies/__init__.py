"""The studies that reproduce the founding papers; ``STUDIES`` lists them for ``orbits reproduce``.

Each study is a module of this package (``python -m orbits.studies.NAME [--quick] [--out DIR]``; the
studies import each other as ``orbits.studies.NAME``) that writes figures, CSV tables, a Markdown summary
and ``claims_NAME.json`` (the papers' claims beside what was computed).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Study:
    name: str
    title: str
    folder: str
    summary: str
    figures: tuple[str, ...]


STUDIES = (
    Study("shen_wang", "Shen & Wang — hunting of a servo with dry friction and the critical dead-zone", "shen_wang",
          "summary.md", ("fig7.png", "critical_curves.png", "existence_vs_reach.png", "census_bistability.png",
                          "series.png")),
    Study("ruderman", "Ruderman — integral action with a Coulomb relay: stick–slip convergence, no limit cycle",
          "ruderman", "summary.md", ("fig4_phase_set1.png", "fig5_x2_set1.png", "fig6_phase_sets2_3.png",
                                     "fig7_x2_sets2_3.png", "fig8_x2_set4.png", "fig8_x2_set4_log.png", "chart_bc.png",
                                     "chart_roots.png", "fig_fourth_order.png")),
    Study("kollar_stepan", "Kollár & Stépán — balancing through a belt with backlash (continuous time)", "kollar_stepan",
          "summary.md", ("linear_chart.png", "cycle_P1_D0.2.png", "cycle_P5_D0.5.png", "fig2.png", "smoothed.png",
                                 "smoothed_corner.png")),
    Study("kollar_stepan_sampled", "Kollár & Stépán — sampled-data control: delayed chart and the chaos question",
          "kollar_stepan", "summary_sampled.md", ("delayed_chart.png", "fig3_attractors.png")),
    Study("forced", "Forced systems — the PWM buck converter's period-doubling cascade and a ball on a vibrating table",
          "forced", "summary.md", ("buck_orbit.png", "buck_cascade.png", "buck_diagram.png", "ball_branches.png",
                                   "ball_chattering.png", "ball_motion.png")),
    Study("describing_functions", "Describing functions beside the exact cycles — right, off, and wrong about existence",
          "describing_functions", "summary.md", ("nyquist.png", "hysteresis_sweep.png")),
)
