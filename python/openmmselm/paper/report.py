"""One HTML page (report.html) showing the rod-analysis figures with captions and tables of their key
numbers, for a person to open in a browser.

    from openmmselm.paper.report import ReportSection, buildReport
    buildReport('out/report.html', [
        ReportSection('Fig. 12: velocity profile', images=['out/fig12.png'],
                      caption='Vx(z)/Vx0 ...', numbers={'SELM': fit.summary()},
                      csvFiles=['out/fig12_selm.csv']),
    ], title='Collective drift-diffusion of rods')

Images are linked by paths relative to the page, so the page and its PNGs can be moved together.
Only the standard library is used; numbers may come from dicts (e.g. the summary() of the analysis
results) or from CSV files written by analysis.saveCsv.
"""
import csv
import html
import numbers
import os
from dataclasses import dataclass, field
from typing import Mapping, Optional, Sequence

__all__ = ['ReportSection', 'buildReport', 'formatValue']

_STYLE = """
body { font-family: sans-serif; max-width: 1100px; margin: 2em auto; padding: 0 1em; color: #222; }
h1 { font-size: 1.6em; } h2 { font-size: 1.25em; border-bottom: 1px solid #ccc; padding-bottom: .2em; }
figure { display: inline-block; margin: .5em 1em .5em 0; vertical-align: top; }
img { max-width: 100%; border: 1px solid #ddd; }
figcaption, .caption { font-size: .9em; color: #444; max-width: 60em; }
table { border-collapse: collapse; margin: .6em 0 1.2em; font-size: .85em; }
th, td { border: 1px solid #ccc; padding: .2em .6em; text-align: right; }
th { background: #f0f0f0; } td:first-child, th:first-child { text-align: left; }
.missing { color: #b00; }
"""


@dataclass
class ReportSection:
    """One section of the page.

    images: PNG paths (absolute, or relative to the current directory); caption: plain text;
    numbers: key numbers, either {name: value} or {row: {column: value}} (e.g. {label: fit.summary()});
    csvFiles: CSV tables to show, each cut to csvMaxRows rows."""
    title: str
    images: Sequence[str] = ()
    caption: str = ''
    numbers: Optional[Mapping] = None
    csvFiles: Sequence[str] = ()
    csvMaxRows: int = 25
    notes: Sequence[str] = field(default_factory=tuple)


def formatValue(value):
    """Text for a table cell: 4 significant digits for reals, 'v ± e' for a (value, error) pair."""
    if isinstance(value, bool) or type(value).__name__ == 'bool_':   # also numpy booleans
        return 'yes' if value else 'no'
    if isinstance(value, tuple) and len(value) == 2 and all(isinstance(v, numbers.Real) for v in value):
        return '%s ± %s' % (formatValue(value[0]), formatValue(value[1]))
    if isinstance(value, numbers.Integral):
        return str(int(value))
    if isinstance(value, numbers.Real):
        return '%.4g' % value
    if isinstance(value, str):
        try:
            return formatValue(int(value)) if value.strip().lstrip('-').isdigit() else formatValue(float(value))
        except ValueError:
            return value
    return str(value)


def _cell(tag, value):
    return '<%s>%s</%s>' % (tag, html.escape(formatValue(value)), tag)


def _rowsTable(header, rows):
    head = '<tr>%s</tr>' % ''.join('<th>%s</th>' % html.escape(str(h)) for h in header)
    body = ''.join('<tr>%s</tr>' % ''.join(_cell('td', v) for v in row) for row in rows)
    return '<table>%s%s</table>' % (head, body)


def _numbersTable(numbers_):
    """{name: value} as a two-column table, or {row: {column: value}} as a grid."""
    if all(isinstance(v, Mapping) for v in numbers_.values()):
        columns = []
        for inner in numbers_.values():
            columns += [c for c in inner if c not in columns]
        rows = [[name] + [inner.get(c, '') for c in columns] for name, inner in numbers_.items()]
        return _rowsTable([''] + columns, rows)
    return _rowsTable(['quantity', 'value'], list(numbers_.items()))


def _csvTable(path, maxRows):
    with open(path, newline='') as f:
        rows = list(csv.reader(f))
    if not rows:
        return '<p class="missing">(empty table %s)</p>' % html.escape(str(path))
    header, body = rows[0], rows[1:]
    note = ''
    if len(body) > maxRows:
        note = '<p class="caption">first %d of %d rows; full table in %s</p>' % (
            maxRows, len(body), html.escape(os.path.basename(path)))
        body = body[:maxRows]
    return _rowsTable(header, body) + note


def _figureHtml(image, pageDir):
    if not os.path.exists(image):
        return '<p class="missing">(missing figure: %s)</p>' % html.escape(str(image))
    src = os.path.relpath(os.path.abspath(image), pageDir).replace(os.sep, '/')
    name = html.escape(os.path.basename(image))
    return '<figure><img src="%s" alt="%s"><figcaption>%s</figcaption></figure>' % (
        html.escape(src, quote=True), name, name)


def _sectionHtml(section, pageDir):
    parts = ['<section><h2>%s</h2>' % html.escape(section.title)]
    parts += [_figureHtml(image, pageDir) for image in section.images]
    if section.caption:
        parts.append('<p class="caption">%s</p>' % html.escape(section.caption))
    if section.numbers:
        parts.append(_numbersTable(section.numbers))
    for path in section.csvFiles:
        parts.append('<h3>%s</h3>' % html.escape(os.path.basename(path)))
        parts.append(_csvTable(path, section.csvMaxRows) if os.path.exists(path)
                     else '<p class="missing">(missing table: %s)</p>' % html.escape(str(path)))
    parts += ['<p class="caption">%s</p>' % html.escape(n) for n in section.notes]
    parts.append('</section>')
    return '\n'.join(parts)


def buildReport(path, sections, title='Collective drift-diffusion of rods', intro=''):
    """Write the HTML page to path (e.g. out/report.html) and return path.  Missing figures or
    tables are marked on the page rather than stopping it from being written."""
    pageDir = os.path.dirname(os.path.abspath(path))
    os.makedirs(pageDir, exist_ok=True)
    body = '\n'.join(_sectionHtml(s, pageDir) for s in sections)
    introHtml = '<p>%s</p>' % html.escape(intro) if intro else ''
    page = ('<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
            '<title>%s</title><style>%s</style></head>\n<body><h1>%s</h1>%s\n%s\n</body></html>\n'
            % (html.escape(title), _STYLE, html.escape(title), introHtml, body))
    with open(path, 'w', encoding='utf-8') as f:
        f.write(page)
    return str(path)
