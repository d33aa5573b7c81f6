"""The report's figures: file name, caption, the trace fields each one plots, and its renderer."""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from matplotlib.figure import Figure

from ltlcraft.report.data import RunData
from ltlcraft.report.draw import png_bytes
from ltlcraft.report.limits import limits_figure
from ltlcraft.report.signals import forces_figure, sync_figure, timeline_figure
from ltlcraft.report.workspace import snapshots_figure, trajectory_figure


@dataclass(frozen=True, slots=True)
class FigureSpec:
    """How to draw one figure, and what it shows from which trace fields."""

    file: str
    title: str
    caption: str
    sources: tuple[str, ...]
    render: Callable[[RunData], Figure]


@dataclass(frozen=True, slots=True)
class RenderedFigure:
    """One figure of the report: its spec and its PNG bytes."""

    spec: FigureSpec
    png: bytes


POSE = "samples[].agents.<ID>.{x, y, theta}"
WORKSPACE = "header.mission.{workspace.bounds, regions, agents[].services}"

FIGURES: tuple[FigureSpec, ...] = (
    FigureSpec("snapshots.png", "The run leg by leg (the paper's Fig. 1)",
               "The start, then one panel per leadership leg at the leg's end: both robots (triangles pointing along "
               "their heading, the leader outlined in bold) and the object between them; each path is "
               "coloured by who led at the time; the leader's goal is filled in its colour.",
               (POSE, "samples[].leader", WORKSPACE, "events: lead, arrive (region), provide (service)",
                "header.plans (goal of a leg that did not arrive)"),
               snapshots_figure),
    FigureSpec("trajectory.png", "Whole trajectory",
               "Both robots' paths over the whole run, coloured by who led, with start and end poses "
               "and the leader's position at each arrival.",
               (POSE, "samples[].leader", WORKSPACE, "events: lead, arrive"),
               trajectory_figure),
    FigureSpec("forces.png", "Forces and funnels",
               "The true axial force F with the follower's funnel [F_d, F_d + ρ_f(t)], the true follower "
               "joint torque with ±ρ_τ(t), and each robot's sensed lateral force; red crosses mark samples "
               "outside a funnel, a red line the loss of contact; the background shows who led.",
               ("samples[].{F, F_d, rho_f, T_f, rho_tau, leader}", "samples[].agents.<ID>.lateral",
                "events: contact_lost (reason)"),
               forces_figure),
    FigureSpec("sync.png", "Synchronisation",
               "The follower's spin detector statistic C_ML (log scale) with its threshold N a_min²/8 "
               "(N = T_syn f_s, f_s = 1/(10 dt)), the leader's spins, the true spin ends (solid) and the "
               "detected ones (dotted); below, the detection error per election.",
               ("samples[].c_ml", "events: spin_start, spin_end, sync_detected (estimate, true spin end)",
                "header.{dt, mission.protocol.t_syn, mission.controllers.detect_a_min}"),
               sync_figure),
    FigureSpec("timeline.png", "Leadership, modes and elections",
               "Who led, and each agent's mode (lead, align, spin, wait, follow) over time, with the "
               "services provided; below, each agent's racing criterion C_i at each election (star: winner).",
               ("samples[].leader", "samples[].agents.<ID>.mode", "events: provide (service), "
                "claim / yield (criterion, N, distance), lead"),
               timeline_figure),
    FigureSpec("limits.png", "Physical limits",
               "Re-derived from the recorded poses and velocities: both joint deflections with ±joint limit, the "
               "lateral force their torques make with its bound 2T(joint limit)/(L0 − F̄/k_s), each robot's "
               "actual (solid) and commanded (faint) speed u and turn rate r with ±limits, and each footprint's "
               "clearance to the nearest wall (negative: outside the arena).",
               (POSE, "samples[].agents.<ID>.{u, r, u_cmd, r_cmd}", "header.mission.{object, robot, agents[].robot, "
                "workspace.bounds}"),
               limits_figure),
)


def render_figures(run: RunData) -> tuple[RenderedFigure, ...]:
    """Draw every figure of the report as PNG bytes."""
    return tuple(RenderedFigure(spec, png_bytes(spec.render(run))) for spec in FIGURES)
