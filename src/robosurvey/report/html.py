"""A small HTML writer for the report: sections, tables, embedded figures."""

from __future__ import annotations

import base64
import html
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Final

from matplotlib.figure import Figure

from robosurvey.plot import figure_bytes

__all__ = ["Page", "figure_png", "table"]


def figure_png(fig: Figure, *, dpi: int = 110) -> bytes:
    """Render a figure to PNG bytes."""
    return figure_bytes(fig, "png", dpi=dpi)


ROUND_OFF: Final = 1e-9
"""Table floats smaller than this in magnitude are round-off of zero; every quantity the
report tabulates (cm, m, degrees, steps, per cent) is either zero or far above it."""


def table(
    header: Sequence[str],
    rows: Sequence[Sequence[object]],
    *,
    caption: str = "",
    raw_columns: Sequence[int] = (),
) -> str:
    """An HTML table; floats are written with 4 significant digits. Cells of ``raw_columns``
    are trusted HTML (the report's own markup), every other cell is escaped."""

    def cell(value: object, column: int) -> str:
        if column in raw_columns:
            return f"<td>{value}</td>"
        if isinstance(value, bool) or not isinstance(value, int | float):
            return f"<td>{html.escape(str(value))}</td>"
        if isinstance(value, float):
            # round-off of an exact zero (5.135e-14) is shown as the 0 it is
            text = "0" if abs(value) < ROUND_OFF else f"{value:.4g}"
        else:
            text = str(value)
        return f'<td class="n">{text}</td>'

    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = "".join(
        "<tr>" + "".join(cell(v, i) for i, v in enumerate(row)) + "</tr>" for row in rows
    )
    cap = f"<caption>{html.escape(caption)}</caption>" if caption else ""
    return f"<table>{cap}<thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


_STYLE = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;max-width:1100px;
margin:2em auto;padding:0 1em;color:#222;line-height:1.45}
h1{font-size:1.6em}h2{border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:2em}
h3{margin-top:1.5em}figure{margin:1em 0}figure img{max-width:100%;border:1px solid #eee}
figcaption{font-size:.9em;color:#555}table{border-collapse:collapse;margin:1em 0;font-size:.9em}
th,td{border:1px solid #ccc;padding:.25em .6em;text-align:left;vertical-align:top}
th{background:#f3f3f3}td.n{text-align:right;font-variant-numeric:tabular-nums}
caption{caption-side:top;text-align:left;font-weight:bold;padding:.3em 0}
.verdict-holds{color:#1e7b34;font-weight:bold}.verdict-fails{color:#b03a2e;font-weight:bold}
.verdict-partly{color:#a66f00;font-weight:bold}code{background:#f5f5f5;padding:0 .2em}
"""

# Marks the page once it has loaded: how many figures decoded, and any script error. The
# report's browser test reads these attributes from the rendered DOM.
_CHECK = """
<script>
window.addEventListener("error", function (e) {
  document.body.setAttribute("data-errors", (document.body.getAttribute("data-errors") || "")
    + e.message + ";");
});
window.addEventListener("load", function () {
  var images = Array.prototype.slice.call(document.images);
  var broken = images.filter(function (i) { return !(i.complete && i.naturalWidth > 0); });
  document.body.setAttribute("data-figures", images.length);
  document.body.setAttribute("data-broken", broken.length);
});
</script>
"""


@dataclass
class _Section:
    anchor: str
    title: str
    parts: list[str] = field(default_factory=list)
    subsections: list[tuple[str, str]] = field(default_factory=list)


@dataclass
class Page:
    """An HTML page built section by section; figures are embedded as data URIs."""

    title: str
    sections: list[_Section] = field(default_factory=lambda: [_Section("", "")])
    _current: int = 0

    def section(self, anchor: str, title: str, *, first: bool = False) -> None:
        """Start a section; ``first`` places it before every other (after the preamble)."""
        new = _Section(anchor, title)
        if first:
            self.sections.insert(1, new)
            self._current = 1
        else:
            self.sections.append(new)
            self._current = len(self.sections) - 1

    def _add(self, fragment: str) -> None:
        self.sections[self._current].parts.append(fragment)

    def heading(self, title: str) -> None:
        """A sub-heading, listed under its section in the contents."""
        section = self.sections[self._current]
        anchor = f"{section.anchor or 'top'}-{len(section.subsections) + 1}"
        section.subsections.append((anchor, title))
        self._add(f'<h3 id="{html.escape(anchor)}">{html.escape(title)}</h3>')

    def text(self, paragraph: str) -> None:
        """A paragraph of trusted HTML (the report's own prose)."""
        self._add(f"<p>{paragraph}</p>")

    def raw(self, fragment: str) -> None:
        """A fragment of trusted HTML (tables from :func:`table`)."""
        self._add(fragment)

    def figure(self, png: bytes, caption: str, *, name: str) -> None:
        """Embed a PNG with a caption; ``name`` is its file name beside the page."""
        data = base64.b64encode(png).decode("ascii")
        self._add(
            f'<figure id="{html.escape(name)}"><img alt="{html.escape(caption)}" '
            f'src="data:image/png;base64,{data}"><figcaption>{html.escape(caption)} '
            f"<small>({html.escape(name)}.png)</small></figcaption></figure>"
        )

    def render(self) -> str:
        """The whole page."""
        toc = "".join(
            f'<li><a href="#{html.escape(s.anchor)}">{html.escape(s.title)}</a>'
            + (
                "<ol>"
                + "".join(
                    f'<li><a href="#{html.escape(a)}">{html.escape(t)}</a></li>'
                    for a, t in s.subsections
                )
                + "</ol>"
                if s.subsections
                else ""
            )
            + "</li>"
            for s in self.sections
            if s.anchor
        )
        body = []
        for s in self.sections:
            if s.anchor:
                body.append(f'<h2 id="{html.escape(s.anchor)}">{html.escape(s.title)}</h2>')
            body.extend(s.parts)
        return (
            '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
            f"<title>{html.escape(self.title)}</title><style>{_STYLE}</style></head><body>"
            f"<h1>{html.escape(self.title)}</h1><nav><ol>{toc}</ol></nav>"
            + "\n".join(body)
            + _CHECK
            + "</body></html>\n"
        )
