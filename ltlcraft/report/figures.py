"""The report's figures: file name, caption, the trace fields each one plots, and its renderer."""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from matplotlib.figure import Figure

from ltlcraft.report.data import RunData
from ltlcraft.report.limits import limits_figure
from ltlcraft.report.signals import forces_figure, sync_figure, timeline_figure
from ltlcraft.report.style import FigureStyle, ImageFormat, figure_bytes, paper_style
from ltlcraft.report.workspace import snapshots_figure, trajectory_figure

MIME = {ImageFormat.PNG: "image/png", ImageFormat.SVG: "image/svg+xml"}


@dataclass(frozen=True, slots=True)
class FigureSpec:
    """How to draw one figure (`name`.png/.pdf/.svg), and what it shows from which trace fields."""

    name: str
    title: str
    caption: str
    sources: tuple[str, ...]
    render: Callable[[RunData, FigureStyle], Figure]

    def file(self, fmt: ImageFormat = ImageFormat.PNG) -> str:
        """The figure's file name in format `fmt`."""
        return f"{self.name}.{fmt.value}"


@dataclass(frozen=True, slots=True)
class RenderedFigure:
    """One figure of the report: its spec, its file's bytes in `format`, and what the HTML page
    embeds (the SVG itself, else a PNG at the same resolution, as browsers do not show PDF)."""

    spec: FigureSpec
    format: ImageFormat
    data: bytes
    embed: bytes
    embed_format: ImageFormat

    @property
    def file(self) -> str:
        """The file name the figure is written to."""
        return self.spec.file(self.format)

    @property
    def mime(self) -> str:
        """The media type of `embed`."""
        return MIME[self.embed_format]


POSE = "samples[].agents.<ID>.{x, y, theta}"
WORKSPACE = "header.mission.{workspace.bounds, regions, agents[].services}"

FIGURES: tuple[FigureSpec, ...] = (
    FigureSpec("snapshots", "The run leg by leg (the paper's Fig. 1)",
               "The start, then one panel per leadership leg (or per chosen leg, `--legs`) at the leg's end: the "
               "regions to scale, both robots (triangles pointing along their heading, the leader outlined in "
               "bold) and the object between them; each path is coloured by who led at the time, earlier legs "
               "faint; the leader's goal is filled in its colour.",
               (POSE, "samples[].leader", WORKSPACE, "events: lead, arrive (region), provide (service)",
                "header.plans (goal of a leg that did not arrive)"),
               snapshots_figure),
    FigureSpec("trajectory", "Whole trajectory",
               "Both robots' paths over the whole run, coloured by who led, with start and end poses "
               "and the leader's position at each arrival.",
               (POSE, "samples[].leader", WORKSPACE, "events: lead, arrive"),
               trajectory_figure),
    FigureSpec("forces", "Forces and funnels",
               "The true axial force F with the follower's funnel [F_d, F_d + ρ_f(t)], the true follower "
               "joint torque with ±ρ_τ(t), and each robot's sensed lateral force; red crosses mark samples "
               "where an agent follows and the force or torque is outside its funnel (the verifier's rule), a "
               "red line the loss of contact; the background shows who led.",
               ("samples[].{F, F_d, rho_f, T_f, rho_tau, leader}", "samples[].agents.<ID>.lateral",
                "events: contact_lost (reason)"),
               forces_figure),
    FigureSpec("sync", "Synchronisation",
               "Top: the follower's spin detector index C_ML (log scale) over the whole run with its threshold "
               "N a_min²/8 (N = T_syn f_s, f_s = 100 Hz) and the leader's spins. Below: one zoom per "
               "synchronisation, from 1 s before the spin to 1.5 s after its end: the detector, the threshold, "
               "the spin, its true end (solid) and the end the follower detected (dotted), with the detection "
               "error t̂ − t; the decision rule is written under the zooms.",
               ("samples[].c_ml", "events: spin_start, spin_end, sync_detected (estimate, true spin end)",
                "header.{dt, mission.protocol.t_syn, mission.controllers.detect_a_min}"),
               sync_figure),
    FigureSpec("timeline", "Leadership, modes and elections",
               "Who led, and each agent's mode (lead, align, spin, wait, follow) over time, with the "
               "services provided; below, each agent's racing criterion C_i at each election (star: winner).",
               ("samples[].leader", "samples[].agents.<ID>.mode", "events: provide (service), "
                "claim / yield (criterion, N, distance), lead"),
               timeline_figure),
    FigureSpec("limits", "Physical limits",
               "Re-derived from the recorded poses and velocities: both joint deflections with ±joint limit, the "
               "lateral force their torques make with its bound 2T(joint limit)/(L0 − F̄/k_s), each robot's "
               "actual (solid) and commanded (faint) speed u and turn rate r with ±limits, and each footprint's "
               "clearance to the nearest wall (negative: outside the arena).",
               (POSE, "samples[].agents.<ID>.{u, r, u_cmd, r_cmd}", "header.mission.{object, robot, agents[].robot, "
                "workspace.bounds}"),
               limits_figure),
)


def draw_figure(spec: FigureSpec, run: RunData, style: FigureStyle) -> Figure:
    """The figure of `spec` for `run`, drawn at the paper sizes of `style`."""
    with paper_style():
        return spec.render(run, style)


def render_figure(spec: FigureSpec, run: RunData, style: FigureStyle, fmt: ImageFormat) -> RenderedFigure:
    """Draw one figure and write it in `fmt` (and as PNG for the page when `fmt` is PDF)."""
    fig = draw_figure(spec, run, style)
    data = figure_bytes(fig, fmt, style.dpi)
    if fmt in MIME:
        return RenderedFigure(spec, fmt, data, data, fmt)
    return RenderedFigure(spec, fmt, data, figure_bytes(fig, ImageFormat.PNG, style.dpi), ImageFormat.PNG)
