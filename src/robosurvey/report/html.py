"""A small HTML writer for the report: sections, tables, embedded figures."""

from __future__ import annotations

import base64
import html
import io
from collections.abc import Sequence
from dataclasses import dataclass, field

from matplotlib.figure import Figure

__all__ = ["Page", "figure_png", "table"]


def figure_png(fig: Figure, *, dpi: int = 110) -> bytes:
    """Render a figure to PNG bytes."""
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi, bbox_inches="tight")
    return buffer.getvalue()


def table(header: Sequence[str], rows: Sequence[Sequence[object]], *, caption: str = "") -> str:
    """An HTML table; floats are written with 4 significant digits."""

    def cell(value: object) -> str:
        if isinstance(value, float):
            return f"{value:.4g}"
        return html.escape(str(value))

    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{cell(v)}</td>" for v in row) + "</tr>" for row in rows)
    cap = f"<caption>{html.escape(caption)}</caption>" if caption else ""
    return f"<table>{cap}<thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


_STYLE = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;max-width:1100px;
margin:2em auto;padding:0 1em;color:#222;line-height:1.45}
h1{font-size:1.6em}h2{border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:2em}
h3{margin-top:1.5em}figure{margin:1em 0}figure img{max-width:100%;border:1px solid #eee}
figcaption{font-size:.9em;color:#555}table{border-collapse:collapse;margin:1em 0;font-size:.9em}
th,td{border:1px solid #ccc;padding:.25em .6em;text-align:right}th{background:#f3f3f3}
td:first-child,th:first-child{text-align:left}caption{caption-side:top;text-align:left;
font-weight:bold;padding:.3em 0}.verdict-holds{color:#1e7b34;font-weight:bold}
.verdict-fails{color:#b03a2e;font-weight:bold}.verdict-partly{color:#a66f00;font-weight:bold}
code{background:#f5f5f5;padding:0 .2em}nav li{margin:.1em 0}
"""


@dataclass
class Page:
    """An HTML page built section by section; figures are embedded as data URIs."""

    title: str
    parts: list[str] = field(default_factory=list)
    toc: list[tuple[str, str]] = field(default_factory=list)

    def section(self, anchor: str, title: str) -> None:
        """Start a section (listed in the table of contents)."""
        self.toc.append((anchor, title))
        self.parts.append(f'<h2 id="{html.escape(anchor)}">{html.escape(title)}</h2>')

    def heading(self, title: str) -> None:
        """A sub-heading."""
        self.parts.append(f"<h3>{html.escape(title)}</h3>")

    def text(self, paragraph: str) -> None:
        """A paragraph of trusted HTML (the report's own prose)."""
        self.parts.append(f"<p>{paragraph}</p>")

    def raw(self, fragment: str) -> None:
        """A fragment of trusted HTML (tables from :func:`table`)."""
        self.parts.append(fragment)

    def figure(self, png: bytes, caption: str, *, name: str) -> None:
        """Embed a PNG with a caption; ``name`` is its file name beside the page."""
        data = base64.b64encode(png).decode("ascii")
        self.parts.append(
            f'<figure id="{html.escape(name)}"><img alt="{html.escape(caption)}" '
            f'src="data:image/png;base64,{data}"><figcaption>{caption}</figcaption></figure>'
        )

    def render(self) -> str:
        """The whole page."""
        toc = "".join(f'<li><a href="#{a}">{html.escape(t)}</a></li>' for a, t in self.toc)
        return (
            '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
            f"<title>{html.escape(self.title)}</title><style>{_STYLE}</style></head><body>"
            f"<h1>{html.escape(self.title)}</h1><nav><ol>{toc}</ol></nav>"
            + "\n".join(self.parts)
            + "</body></html>\n"
        )
