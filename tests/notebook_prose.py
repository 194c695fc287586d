"""Numbers in a notebook's prose come from the computation (issue 31, item 1).

Every number in a markdown cell, or in a `#` comment of a code cell, must be one of these:

1. an input: a numeric literal of the notebook's code (an assert on a value puts the number there too), or one
   simple step from a non-integer literal a: a/2, 2a, 1/a, and a ± 1, a ± 2 for a >= 1 (1.25 = 2.5/2, 0.5 = 2.5 - 2,
   100 = 1/0.01); a percentage p % is an input when p/100 or 1 ± p/100 is a literal (a tolerance 0.1, a factor
   1.18). Not the sums, products and ratios of any two literals: among a notebook's few hundred they match nearly
   every two- or three-digit number (1.39 = 1.4 - 0.01), and a wrong number would pass;
2. a formula constant: inside LaTeX math ($…$, $$…$$, \\(…\\), \\[…\\]) an integer up to 100 or a simple decimal
   (one significant digit, or a multiple of 1/4: 0.5, 0.25, 1.5); a percentage, a number with a power of ten or
   with more digits is checked inside math as anywhere else;
3. a reference: a year 1900-2100 in parentheses or after a name, a section, figure, cell, notebook, issue, item,
   step, table or equation number ("Fig. 3", "§7e", "notebook 05b", "cells 3 and 4"; not when a unit follows), a
   list or heading number at the start of a line; link targets, URLs and HTML are not prose;
4. computed: a number in the notebook's stored outputs (stream, text/plain, text/markdown, text/latex, text/html;
   masked as notebooks/sanitize.cfg masks them for nbval; a cell marked NBVAL_IGNORE_OUTPUT does not count) equal to
   it at the prose's precision: "0.119" matches 0.1192, as |0.1192 - 0.119| <= 0.0005. After ≈, ~, \\approx or \\sim
   the tolerance is one digit coarser, at most 10 % (never finer than the prose's own). A percentage p % matches a
   printed p, or a ratio r whose 100 r or 100 |r - 1| is p at that precision;
5. opted out, with a reason: `<!-- prose-number: 3.6 — from benchmarks/RESULTS.md, not computed here -->` in the
   markdown cell, or `# prose-number: 3.6 — reason` in the code cell (the numbers, then —, –, ; or ":", then
   the reason). An opt-out without a reason, or naming a number that its cell does not state, is itself a finding.

Numbers are read with their scientific forms (1e-4, 10^{-4}, 10⁻⁴, 2·10⁻⁵, 1.7\\cdot10^{-5}, 3 × 10^4) and
percentages (7.5 %, 10\\%, 6\\,\\%); signs are ignored. Cells are counted from 0, as nbval counts them. Nothing is
executed: the check reads the stored outputs.

    python tests/notebook_prose.py notebooks/*.ipynb    # a line a finding and exit 1; exit 0 when there is none
"""
import bisect
import configparser
import io
import math
import pathlib
import re
import sys
import tokenize
from dataclasses import dataclass
from decimal import Decimal

import nbformat

SUPERSCRIPTS = str.maketrans("⁰¹²³⁴⁵⁶⁷⁸⁹⁻⁺", "0123456789-+")
NUMBER = re.compile(r"""
    (?<![\w\\])(?<!\d\.)(?P<mant>\d+(?:\.\d+)?)
    (?: [eE](?P<e1>[-+−]?\d+)
      | \s*(?:·|×|\\cdot|\\times)\s*10\s*(?:\^\s*\{?\s*(?P<e2>[-+−]?\d+)\s*\}?|(?P<e3>[⁻⁺]?[⁰¹²³⁴⁵⁶⁷⁸⁹]+))
      | (?<=10)(?:\^\s*\{?\s*(?P<e4>[-+−]?\d+)\s*\}?|(?P<e5>[⁻⁺]?[⁰¹²³⁴⁵⁶⁷⁸⁹]+)) )?
    (?P<pct>(?:\s|\\,|\\\s)?(?:%|\\%))?
    (?!\w|\.\d)""", re.X)
LOOSE = re.compile(r"(≈|~|∼|\\approx|\\sim)[\s${]*$")
REFERENCE = re.compile(r"""(?:\b(?:[Ff]igs?\.?|[Ff]igures?|[Ss]ections?|[Cc]ells?|[Nn]otebooks?|[Ii]ssues?|[Ii]tems?
    |[Ss]teps?|[Tt]ables?|[Ee]qs?\.|[Ee]quations?|[Cc]hapters?|[Pp]arts?|[Pp]ages?|[Ll]ines?|[Rr]ows?|[Cc]olumns?)
    |§)[\s~]*\(?\d+[a-z]?(?:\.\d+)*\)?(?:\s*(?:,|&|and|or|to|–|-)\s*\(?\d+[a-z]?(?:\.\d+)*\)?)*""", re.X)
LINE_START = re.compile(r"^[ \t>]*(?:#+[ \t]*\d+[a-z]?(?:\.\d+)*\.?|\d+[.)])(?=[ \t])", re.M)
NOT_PROSE = re.compile(r"<!--.*?-->|\]\([^)\s]*\)|https?://\S+|</?[a-zA-Z][^>]*>", re.S)
MATH = re.compile(r"\$\$.+?\$\$|\$.+?\$|\\\(.+?\\\)|\\\[.+?\\\]", re.S)
OPT_OUT = re.compile(r"prose-number:(?P<body>.*?)(?:-->|$)", re.M | re.S)
SEPARATOR = re.compile(r"—|–|;|:|\s-\s")
YEAR_BEFORE = re.compile(r"(?:[A-Z][\w-]+(?: et al\.)?,?|\()\s*$")
UNIT = re.compile(r"\s*(?:[µnmk]?m|[pn]N|k?Pa|m?s|%)\b")


@dataclass
class Finding:
    notebook: str
    cell: int
    number: str
    context: str
    why: str = "is not computed, not an input, and not opted out"

    def __str__(self):
        if self.number:
            return f'{self.notebook}:cell {self.cell}: number {self.number} in "{self.context}" {self.why}'
        return f'{self.notebook}:cell {self.cell}: "{self.context}" {self.why}'


@dataclass
class Number:
    text: str
    value: float     # absolute value
    tol: float       # half a unit of the last digit stated (loosened after ≈ or ~)
    percent: bool
    in_math: bool
    start: int


def parse(match, text, in_math=False):
    """The Number of a NUMBER match: its value, the tolerance its digits state, and whether ≈ / ~ loosen it."""
    exp = next((match[g] for g in ("e1", "e2", "e3", "e4", "e5") if match[g]), None)
    exp = int(exp.translate(SUPERSCRIPTS).replace("−", "-")) if exp else 0
    mant = "1" if match["e4"] or match["e5"] else match["mant"]
    digits = Decimal(mant)
    value = float(digits.scaleb(exp))
    quantum = 10.0 ** (digits.as_tuple().exponent + exp)
    tol = quantum / 2
    if LOOSE.search(text[max(0, match.start() - 12):match.start()]):
        tol = max(tol, min(5 * quantum, 0.1 * value))
    return Number(match[0].strip(), value, tol, bool(match["pct"]), in_math, match.start())


def formula_constant(n: Number, match) -> bool:
    plain = not any(match[g] for g in ("e1", "e2", "e3", "e4", "e5", "pct"))
    simple = n.value <= 100 and (n.value == int(n.value) or len(match["mant"].replace(".", "").strip("0")) == 1
                                 or (4 * n.value) == int(4 * n.value))
    return n.in_math and plain and simple


def masked(text: str) -> str:
    """The text with what is not prose (HTML comments and tags, link targets, URLs, references, list numbers)
    blanked out, position for position."""
    def blank(m):
        return m[0] if m.re is REFERENCE and UNIT.match(m.string, m.end()) else re.sub(r"[^\n]", " ", m[0])
    for pattern in (NOT_PROSE, OPT_OUT, REFERENCE, LINE_START):
        text = pattern.sub(blank, text)
    return text


def numbers(text: str) -> list[Number]:
    """The numbers of a piece of prose that are neither references nor formula constants."""
    clean = masked(text)
    spans = [m.span() for m in MATH.finditer(clean)]
    out = []
    for m in NUMBER.finditer(clean):
        n = parse(m, clean, any(a < m.start() < b for a, b in spans))
        if formula_constant(n, m):
            continue
        if (m["mant"].isdigit() and 1900 <= n.value <= 2100 and not m["pct"]
                and (YEAR_BEFORE.search(clean[max(0, m.start() - 40):m.start()]) or
                     re.match(r"\s*\)", clean[m.end():]))):
            continue
        out.append(n)
    return out


def opt_outs(text: str):
    """(numbers named, reason, the opt-out's text) of each `prose-number:` in the text."""
    for m in OPT_OUT.finditer(text):
        sep = SEPARATOR.search(m["body"])
        head, reason = (m["body"][:sep.start()], m["body"][sep.end():]) if sep else (m["body"], "")
        named = [parse(n, head).value for n in NUMBER.finditer(head)]
        yield named, reason.strip(), ("prose-number:" + m["body"]).strip()


def _sanitizers(path: pathlib.Path):
    cfg = configparser.ConfigParser(interpolation=None)
    cfg.read(path.parent / "sanitize.cfg")
    return [(re.compile(cfg[s]["regex"]), cfg[s]["replace"]) for s in cfg.sections()]


def _code_tokens(source: str):
    """The tokens of a code cell (IPython's % and ! lines left out); an unreadable cell gives none."""
    lines = "\n".join("" if line.lstrip().startswith(("%", "!")) else line for line in source.splitlines())
    try:
        return list(tokenize.generate_tokens(io.StringIO(lines + "\n").readline))
    except (tokenize.TokenError, SyntaxError, IndentationError):
        return []


def _literal(token: str) -> float:
    digits = token.replace("_", "")
    return abs(float(int(digits, 0) if digits[:2].lower() in ("0x", "0o", "0b") else digits))


def _key(x: float) -> str:
    """Equality of numbers to 10 digits (an input's arithmetic is exact: 2.5/2 is 1.25, not about it)."""
    return f"{abs(x):.10g}"


class Notebook:
    """What a notebook's prose may state: its inputs (literals and their simple arithmetic) and its outputs."""

    def __init__(self, path):
        self.path = pathlib.Path(path)
        self.nb = nbformat.read(self.path, as_version=4)
        literals, outputs = set(), []
        masks = _sanitizers(self.path)
        for cell in self.nb.cells:
            if cell.cell_type != "code":
                continue
            for tok in _code_tokens(cell.source):
                if tok.type == tokenize.NUMBER and not tok.string.endswith(("j", "J")):
                    literals.add(_literal(tok.string))
            if "NBVAL_IGNORE_OUTPUT" in cell.source or "nbval-ignore-output" in cell.metadata.get("tags", []):
                continue
            for out in cell.get("outputs", []):
                texts = [out.get("text", "")] + [str(v) for k, v in out.get("data", {}).items()
                                                 if k in ("text/plain", "text/markdown", "text/latex", "text/html")]
                for text in texts:
                    for regex, replace in masks:
                        text = regex.sub(replace, text)
                    outputs += [parse(m, text).value for m in NUMBER.finditer(text)]
        self.literals = {_key(x) for x in literals}
        self.inputs = set(self.literals)
        for a in (x for x in literals if x != int(x)):
            self.inputs.update(_key(c) for c in (a / 2, 2 * a) + ((1 / a,) if a else ()))
            self.inputs.update(_key(a + k) for k in (-2, -1, 1, 2) if a >= 1)
        self.outputs = sorted(outputs)
        self.ratios = sorted([100 * x for x in outputs] + [100 * abs(x - 1) for x in outputs])

    def computed(self, n: Number) -> bool:
        def near(values, x):
            i = bisect.bisect_left(values, x - n.tol * (1 + 1e-9))
            return i < len(values) and values[i] <= x + n.tol * (1 + 1e-9)
        return near(self.outputs, n.value) or (n.percent and near(self.ratios, n.value))

    def allowed(self, n: Number) -> bool:
        if n.percent:
            return any(_key(r) in self.literals for r in (n.value / 100, 1 + n.value / 100, 1 - n.value / 100))
        return _key(n.value) in self.inputs

    def prose(self):
        """(cell index, text) of each markdown cell, and of each code cell its comments (one text a cell)."""
        for i, cell in enumerate(self.nb.cells):
            if cell.cell_type == "markdown":
                yield i, cell.source
            elif cell.cell_type == "code":
                yield i, "\n".join(t.string.lstrip("#") for t in _code_tokens(cell.source) if t.type == tokenize.COMMENT)


def check(path) -> list[Finding]:
    """The findings of one notebook: its prose numbers that are not allowed, and opt-outs that give no reason."""
    nb = Notebook(path)
    findings = []
    for i, text in nb.prose():
        found = numbers(text)
        opted = set()
        for named, reason, raw in opt_outs(text):
            short = raw if len(raw) < 80 else raw[:77] + "..."
            if not re.search(r"[A-Za-z]{2}", reason):
                findings.append(Finding(nb.path.name, i, "", short, "is an opt-out that states no reason"))
            for v in named:
                if not any(math.isclose(v, n.value, rel_tol=1e-12) for n in found):
                    findings.append(Finding(nb.path.name, i, _key(v), short, "is opted out but not stated in the cell"))
            opted |= {_key(v) for v in named} if reason else set()
        for n in found:
            if _key(n.value) in opted or nb.allowed(n) or nb.computed(n):
                continue
            context = re.sub(r"\s+", " ", text[max(0, n.start - 40):n.start + len(n.text) + 40]).strip()
            findings.append(Finding(nb.path.name, i, n.text, context))
    return findings


def main(argv=None) -> int:
    paths = (argv if argv is not None else sys.argv[1:]) or sorted(str(p) for p in
                                                                   pathlib.Path("notebooks").glob("*.ipynb"))
    findings = [f for p in paths for f in check(p)]
    for f in findings:
        print(f)
    return 1 if findings else 0


if __name__ == "__main__":
    sys.exit(main())
