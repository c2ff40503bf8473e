"""Text labels on figures: the paper's notation in mathtext, and placement inside the axes
without overlaps.

Peak labels come from :mod:`millvib.analysis.peaks` as plain text ("6*f_axis (near f1)",
"BPFI-3*f_axis"); :func:`mathtext` writes them as the paper does ($6f_{axis}$,
BPFI$-3f_{axis}$). :func:`place_labels` puts each label at the first of a list of candidate
positions around its point whose box lies inside the axes and meets no box placed before it
(nor any box it is told to avoid, such as the natural-frequency markers); a label that fits
nowhere is left out rather than drawn over another. Placed texts carry ``gid`` values
(:data:`PEAK_GID`, :data:`MARKER_GID`) so that tests can find them on the rendered figure.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.backend_bases import RendererBase
    from matplotlib.figure import Figure
    from matplotlib.text import Text
    from matplotlib.transforms import Bbox

#: ``gid`` of a peak (or line) label and of a natural-frequency marker label.
PEAK_GID = "millvib-peak-label"
MARKER_GID = "millvib-marker-label"

#: Space kept between a label and the axes frame or another label [pixels at draw dpi].
MARGIN_PX = 2.0

_NAMES = {"f_axis": r"f_{\mathrm{axis}}", "BPFO": r"\mathrm{BPFO}", "BPFI": r"\mathrm{BPFI}",
          "FTF": r"\mathrm{FTF}", "BSF": r"\mathrm{BSF}"}
_TERM = re.compile(r"^(?:(\d+)\s*\*\s*)?([A-Za-z_]\w*)$")


def ordinal(n: int) -> str:
    """``1st``, ``2nd``, ``3rd``, ``4th``, ..., ``11th``, ``12th``, ``13th``, ``21st``."""
    if 10 <= n % 100 <= 20:
        return f"{n}th"
    suffix = {1: "st", 2: "nd", 3: "rd"}.get(n % 10, "th")
    return f"{n}{suffix}"


def _term(text: str) -> str | None:
    m = _TERM.match(text.strip())
    if m is None:
        return None
    k, name = m.groups()
    if name in _NAMES:
        symbol = _NAMES[name]
    elif re.fullmatch(r"f\d+", name):
        symbol = f"f_{{{name[1:]}}}"
    else:
        return None
    return (k or "") + symbol


def mathtext(label: str) -> str:
    """A line label of :mod:`millvib.analysis.peaks` in the paper's notation, as matplotlib
    mathtext: ``"6*f_axis (near f1)"`` -> ``"$6f_{\\mathrm{axis}}$ (near $f_{1}$)"``.
    A label it does not recognise is returned unchanged (with ``$`` escaped)."""
    main, near = label, ""
    m = re.match(r"^(.*?)\s*\(near (f\d+)\)$", label)
    if m is not None:
        main, near = m.group(1), m.group(2)
    parts = re.split(r"\s*([+-])\s*", main.strip())
    terms = [_term(p) for p in parts[::2]]
    if not main.strip() or any(t is None for t in terms):
        return label.replace("$", r"\$")
    math = str(terms[0])
    for sign, term in zip(parts[1::2], terms[1:], strict=True):
        math += f" {sign} {term}"
    text = f"${math}$"
    if near:
        text += f" (near ${_term(near)}$)"
    return text


def renderer_of(fig: Figure) -> RendererBase:
    """A renderer for measuring text on ``fig``, with the layout done (an Agg canvas is
    attached to a bare Figure; no pyplot state is touched)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = fig.canvas
    if not hasattr(canvas, "get_renderer"):
        canvas = FigureCanvasAgg(fig)
    canvas.draw()
    return canvas.get_renderer()


def _inside(box: Bbox, frame: Bbox) -> bool:
    return (box.x0 >= frame.x0 + MARGIN_PX and box.x1 <= frame.x1 - MARGIN_PX
            and box.y0 >= frame.y0 + MARGIN_PX and box.y1 <= frame.y1 - MARGIN_PX)


def _overlaps(box: Bbox, others: Iterable[Bbox]) -> bool:
    return any(box.x0 < o.x1 + MARGIN_PX and box.x1 > o.x0 - MARGIN_PX
               and box.y0 < o.y1 + MARGIN_PX and box.y1 > o.y0 - MARGIN_PX for o in others)


#: Candidate placements of a point label: (dx, dy) offset [points], ha, va. Above the point
#: first, then to its sides, then higher up.
POINT_CANDIDATES: tuple[tuple[float, float, str, str], ...] = (
    (0, 4, "center", "bottom"), (3, 4, "left", "bottom"), (-3, 4, "right", "bottom"),
    (5, 0, "left", "center"), (-5, 0, "right", "center"),
    (0, 16, "center", "bottom"), (3, 16, "left", "bottom"), (-3, 16, "right", "bottom"),
    (0, 28, "center", "bottom"), (3, 28, "left", "bottom"), (-3, 28, "right", "bottom"),
    (0, 40, "center", "bottom"), (0, 52, "center", "bottom"),
)


def place_labels(
    ax: Axes,
    items: Sequence[tuple[float, float, str]],
    avoid: Sequence[Text] = (),
    candidates: Sequence[tuple[float, float, str, str]] = POINT_CANDIDATES,
    renderer: RendererBase | None = None,
    leaders: bool = True,
    **text_kw: Any,
) -> list[Text]:
    """Label the data points ``items`` = (x, y, text) on ``ax``, in order (the most
    important first), each at the first candidate offset whose box is inside the axes and
    clear of every label placed so far and of ``avoid``; ``leaders`` draws a thin line from
    a label moved off its first place to its point. Returns the placed texts."""
    fig = ax.get_figure()
    assert fig is not None
    renderer = renderer or renderer_of(fig)  # type: ignore[arg-type]
    frame = ax.get_window_extent(renderer)
    taken = [t.get_window_extent(renderer) for t in avoid]
    placed: list[Text] = []
    style: dict[str, Any] = {"fontsize": 8, "gid": PEAK_GID,
             "bbox": {"boxstyle": "square,pad=0.1", "fc": "white", "ec": "none",
                      "alpha": 0.7}} | text_kw
    for x, y, text in items:
        for n, (dx, dy, ha, va) in enumerate(candidates):
            # Beyond the first choice a thin leader line says which point the label names.
            leader = None if n == 0 or not leaders else {
                "arrowstyle": "-", "lw": 0.5, "color": "0.45", "shrinkA": 0, "shrinkB": 1}
            t = ax.annotate(text, (x, y), textcoords="offset points", xytext=(dx, dy),
                            ha=ha, va=va, annotation_clip=False, arrowprops=leader, **style)
            t.set_in_layout(False)
            box = t.get_window_extent(renderer)
            if _inside(box, frame) and not _overlaps(box, taken):
                taken.append(box)
                placed.append(t)
                break
            t.remove()
    return placed


def marker_label(ax: Axes, x: float, text: str, renderer: RendererBase | None = None,
                 **text_kw: Any) -> Text:
    """Label a vertical marker at data ``x`` just below the top of the axes, on the side of
    the line that keeps the label inside."""
    fig = ax.get_figure()
    assert fig is not None
    renderer = renderer or renderer_of(fig)  # type: ignore[arg-type]
    frame = ax.get_window_extent(renderer)
    style: dict[str, Any] = {"fontsize": 9, "color": "0.35", "gid": MARKER_GID} | text_kw
    for dx, ha in ((3, "left"), (-3, "right")):
        t = ax.annotate(text, (x, 1.0), xycoords=ax.get_xaxis_transform(),
                        textcoords="offset points", xytext=(dx, -3), ha=ha, va="top",
                        annotation_clip=False, **style)
        t.set_in_layout(False)
        if _inside(t.get_window_extent(renderer), frame):
            return t
        t.remove()
    t = ax.annotate(text, (x, 1.0), xycoords=ax.get_xaxis_transform(),  # axes too narrow
                    textcoords="offset points", xytext=(3, -3), ha="left", va="top",
                    annotation_clip=False, clip_on=True, **style)
    t.set_in_layout(False)
    return t
