"""The integrity report of an assignment: flags for a person to look at — never a score.

Four kinds of flag, each computed outside the students' kernels from what ``lelib grade``
already has (the submitted notebooks, the answers handed to the grader, each student's
variant):

``another-arm``
    answers that are wrong for the student's own arm but right for a classmate's (copied).
    Every answer and every arm's reference is evaluated at the same fixed points of the joint
    coordinates and g (a *fingerprint*); a wrong answer whose fingerprint is another arm's
    reference is a match.  One match of an answer that depends on q, or two of constants with
    the same classmate, make a flag: small constants (``m222 = 3``) coincide by chance.
``paper-arm``
    answers written in the paper's symbols that are the paper's published answer (its worked
    solution is public) while the student's arm has other numbers.
``same-source``
    answer cells whose sources are identical across students after normalisation — layout and
    comments, names (renamed in order of appearance) and the order of the terms of sums and
    products do not count — and that are not the released template or a trivial line.
``lelib-call`` / ``file-read``
    answer cells that call lelib's dynamics (``coefficient``, ``M_links`` …, any ``lelib``
    import) or read files (``open``, ``read_text``, ``listdir``, ``nbformat.read`` … or a
    course directory's file name such as ``gradebook.db``, ``source/``, ``autograded``).
``metadata``
    submissions whose notebook structure was edited: graded or answer cells removed or
    duplicated, grade ids not in the release, nbgrader flags or points changed, a locked
    cell's text changed.

:class:`IntegrityReport` writes ``integrity-<assignment>.csv`` and a readable
``integrity-<assignment>.html`` next to the grades.
"""
from __future__ import annotations

import ast
import csv
import hashlib
import html
import io
import math
import re
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

__all__ = ["Flag", "IntegrityReport", "fingerprint", "answer_facts", "class_facts",
           "copied_answers", "normalised_source",
           "identical_sources", "suspicious_calls", "answer_cell_flags", "metadata_edits",
           "KINDS", "DYNAMICS_NAMES"]

#: the kinds of flag, in the report's order, with what each means
KINDS = {
    "another-arm": "answers right for a classmate's arm, not for the student's own",
    "paper-arm": "answers written for the paper's arm (its worked solution is public)",
    "same-source": "answer cells identical across students after normalisation",
    "lelib-call": "answer cells that call lelib's dynamics or import lelib",
    "file-read": "answer cells that read files",
    "metadata": "notebook structure edited (cells removed, duplicated, grade ids or flags changed)",
}

#: lelib names whose use in an answer cell computes the answer instead of deriving it
DYNAMICS_NAMES = frozenset(
    "coefficient coefficients M S K M_links S_links K_links Q_G Q_G_links Q_D C "
    "christoffel_symbols velocity_terms kinetostatics dynamics_terms kinetic_energy "
    "potential_energy link_terms totals reference exercises load_model paper_3dof A dA "
    "link_transform frames twists pseudo_inertia thin_tube box point_mass slender_rod "
    "solid_cylinder sphere my_variant variants practice".split())
_FILE_CALLS = frozenset("open read_text read_bytes listdir scandir walk glob iglob rglob "
                        "loadtxt genfromtxt read_csv load loads".split())
_FILE_WORDS = re.compile(r"gradebook\.db|nbgrader_config|(?:^|[/\\])(?:source|release|submitted|"
                         r"autograded|feedback|solutions)(?:[/\\]|$)|\.ipynb|lelib-variants\.json")


@dataclass(frozen=True)
class Flag:
    """One thing for a person to look at."""

    student: str
    kind: str
    where: str                      # an item, a cell, or '' for the notebook
    detail: str
    others: tuple = ()              # the classmates involved

    def row(self):
        return [self.student, self.kind, self.where, self.detail, " ".join(self.others)]


# =======================================================================================
# answers right for another arm
# =======================================================================================
_POINTS = 6


def _probe_values(names):
    """Fixed points for q1 … and g, the same for every arm: q in (0.3, 1.3) is a fair angle
    and a fair slide length alike; fixed so that every fingerprint is comparable."""
    out = {}
    for name in sorted(names):
        h = hashlib.sha256(("lelib-integrity:" + name).encode()).digest()
        out[name] = [0.3 + (h[2 * i] * 256 + h[2 * i + 1]) / 65535.0 for i in range(_POINTS)]
    return out


def fingerprint(value, symbols):
    """The values of ``value`` (sympy scalar or matrix) at the fixed points, rounded to 9
    significant digits, as a tuple — or None when it cannot be evaluated there (free symbols
    other than ``symbols``, non-finite values, not an expression)."""
    import sympy as sp
    if value is None or isinstance(value, (str, bool)):
        return None
    try:
        v = sp.sympify(value)
    except (sp.SympifyError, TypeError, ValueError):
        return None
    entries = list(v) if isinstance(v, sp.MatrixBase) else [v]
    if not all(isinstance(e, sp.Expr) for e in entries):
        return None
    names = {s.name for e in entries for s in e.free_symbols}
    if not names <= set(symbols):
        return None
    pts = _probe_values(symbols)
    out = []
    for k in range(_POINTS):
        sub = {s: pts[s.name][k] for e in entries for s in e.free_symbols}
        for e in entries:
            try:
                x = complex(e.evalf(15, subs=sub))
            except (TypeError, ValueError, ZeroDivisionError):
                return None
            if not (math.isfinite(x.real) and abs(x.imag) < 1e-9 * max(1.0, abs(x.real))):
                return None
            out.append(float(f"{x.real:.9g}"))
    return (v.shape if isinstance(v, sp.MatrixBase) else ()), tuple(out)


def _depends_on_q(value):
    import sympy as sp
    try:
        return any(re.fullmatch(r"q\d+", s.name) for s in sp.sympify(value).free_symbols)
    except (sp.SympifyError, TypeError, ValueError, AttributeError):
        return False


def _same(a, b):
    if a is None or b is None or a[0] != b[0] or len(a[1]) != len(b[1]):
        return False
    return all(math.isclose(x, y, rel_tol=1e-8, abs_tol=1e-10) for x, y in zip(a[1], b[1]))


def answer_facts(item, value, variant, *, reference=None, paper=None):
    """What the class comparison needs of one answer, as JSON-able data — computed where the
    arm's reference is at hand (the grader's check): ``{"answer": fingerprint or None,
    "reference": fingerprint or None, "q": the answer depends on q, "paper": the answer is the
    paper's arm's, in its symbols, while this arm has numbers}``."""
    from ..teach.variants import Variant
    ref_fp = (_reference_fingerprint(variant, item) if reference is None
              else fingerprint(reference, variant.symbols))
    fp = fingerprint(value, variant.symbols)
    facts = {"answer": _plain(fp), "reference": _plain(ref_fp), "q": _depends_on_q(value), "paper": False}
    if fp is None and not variant.is_paper:
        paper = paper or Variant.paper()
        pfp = fingerprint(value, paper.symbols)
        pref = _reference_fingerprint(paper, item)
        facts["paper"] = pfp is not None and pref is not None and _same(pfp, pref)
    return facts


@lru_cache(maxsize=1024)
def _reference_fingerprint(variant, item):
    """The fingerprint of ``item``'s reference on ``variant``'s arm (None without one): the same
    for every submission of that arm, so computed once per grading process."""
    try:
        return fingerprint(variant.reference(item), variant.symbols)
    except (ValueError, TypeError):
        return None


def _plain(fp):
    return None if fp is None else [list(fp[0]), list(fp[1])]


def _fp(x):
    return None if x is None else (tuple(x[0]), tuple(x[1]))


def class_facts(answers, variants):
    """``{student: {"arm": arm id, "items": {item: answer_facts}}}`` from decoded answers
    ``{student: {item: value}}`` and arms ``{student: Variant}`` (tests, small classes; the
    grader records the same per submission as it checks)."""
    return {s: {"arm": variants[s].arm_id,
                "items": {i: answer_facts(i, v, variants[s]) for i, v in items.items()}}
            for s, items in answers.items() if s in variants}


def copied_answers(facts):
    """``another-arm`` and ``paper-arm`` flags from :func:`class_facts`-shaped data."""
    flags = []
    students = sorted(facts)
    for s in students:
        mine = facts[s]
        matched = {}                               # other student -> [(item, depends on q)]
        paper_items = []
        for item, f in sorted(mine["items"].items()):
            own, fp = _fp(f.get("reference")), _fp(f.get("answer"))
            if f.get("paper"):
                paper_items.append(item)
                continue
            if fp is None or (own is not None and _same(fp, own)):
                continue                           # unreadable, or right for the student's own arm
            for t in students:
                theirs = facts[t]
                if t == s or theirs["arm"] == mine["arm"] or item not in theirs["items"]:
                    continue
                other = _fp(theirs["items"][item].get("reference"))
                if other is not None and not _same(other, own) and _same(fp, other):
                    matched.setdefault(t, []).append((item, bool(f.get("q"))))
        for t, items in sorted(matched.items()):
            if any(dep for _, dep in items) or len(items) >= 2:
                names = ", ".join(i for i, _ in items)
                flags.append(Flag(s, "another-arm", names,
                                  f"{len(items)} answer(s) ({names}) are right for {t}'s arm "
                                  f"({facts[t]['arm']}), not for {s}'s ({mine['arm']})", (t,)))
        if paper_items:
            names = ", ".join(paper_items)
            flags.append(Flag(s, "paper-arm", names,
                              f"{len(paper_items)} answer(s) ({names}) are the paper's arm's, in its "
                              f"symbols, while {s}'s arm ({mine['arm']}) has its own numbers"))
    return flags


# =======================================================================================
# identical sources
# =======================================================================================
class _Sort(ast.NodeTransformer):
    """Sums and products as sorted operand lists: ``a - b`` is ``a + (-1)*b`` and ``-x`` is
    ``(-1)*x``, so that where a minus sign is written does not matter."""

    def visit_UnaryOp(self, node):
        if isinstance(node.op, ast.USub):
            return self.visit(ast.BinOp(ast.Constant(-1), ast.Mult(), node.operand))
        return self.generic_visit(node)

    def visit_BinOp(self, node):
        if isinstance(node.op, ast.Sub):
            node = ast.BinOp(node.left, ast.Add(), ast.BinOp(ast.Constant(-1), ast.Mult(), node.right))
        self.generic_visit(node)
        if isinstance(node.op, (ast.Add, ast.Mult)):
            op = type(node.op)
            ops = self._flatten(node, op)
            ops.sort(key=lambda n: ast.dump(_blank(n)))
            out = ops[0]
            for o in ops[1:]:
                out = ast.BinOp(out, op(), o)
            return out
        return node

    def _flatten(self, node, op):
        if isinstance(node, ast.BinOp) and isinstance(node.op, op):
            return self._flatten(node.left, op) + self._flatten(node.right, op)
        return [node]


def _blank(node):
    """A copy with every name blanked (sort keys that do not depend on the names)."""
    import copy
    n = copy.deepcopy(node)
    for x in ast.walk(n):
        if isinstance(x, ast.Name):
            x.id = "_"
        elif isinstance(x, ast.arg):
            x.arg = "_"
    return n


def normalised_source(source):
    """The source with layout, comments, names and the order of terms normalised away: two
    cells that differ only in those give the same string."""
    try:
        tree = ast.parse(source or "")
    except SyntaxError:
        return " ".join(str(source).split())
    tree = _Sort().visit(tree)
    names = {}
    for x in ast.walk(tree):
        if isinstance(x, ast.Name):
            x.id = names.setdefault(x.id, f"v{len(names)}")
        elif isinstance(x, ast.arg):
            x.arg = names.setdefault(x.arg, f"v{len(names)}")
    return ast.dump(tree, annotate_fields=False)


def _size(source):
    try:
        return sum(1 for _ in ast.walk(ast.parse(source or "")))
    except SyntaxError:
        return len(str(source).split())


def identical_sources(sources, templates=None, *, min_nodes=14):
    """``same-source`` flags: ``sources`` ``{student: {cell: source}}``; ``templates``
    ``{cell: released source}`` (identical to the release is not a flag); cells of fewer than
    ``min_nodes`` syntax nodes (``m222 = 3``) are not compared."""
    templates = {c: normalised_source(s) for c, s in (templates or {}).items()}
    groups = {}
    for student, cells in sources.items():
        for cell, src in cells.items():
            if not (src or "").strip() or _size(src) < min_nodes:
                continue
            norm = normalised_source(src)
            if templates.get(cell) == norm:
                continue
            groups.setdefault((cell, norm), []).append(student)
    flags = []
    for (cell, _), students in sorted(groups.items()):
        if len(students) < 2:
            continue
        students = sorted(students)
        for s in students:
            others = tuple(t for t in students if t != s)
            flags.append(Flag(s, "same-source", cell,
                              f"the source of {cell} is identical (after normalisation) to "
                              f"{', '.join(others)}'s", others))
    return flags


# =======================================================================================
# lelib calls, file reads
# =======================================================================================
def suspicious_calls(source):
    """``[(kind, text)]``: lelib imports and dynamics names, file reads, in one cell."""
    found = []
    try:
        tree = ast.parse(source or "")
    except SyntaxError:
        text = str(source)
        if re.search(r"\blelib\b", text):
            found.append(("lelib-call", "mentions lelib (the cell does not parse)"))
        if _FILE_WORDS.search(text) or re.search(r"\bopen\s*\(", text):
            found.append(("file-read", "mentions files (the cell does not parse)"))
        return found
    lelib_names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name.split(".")[0] == "lelib":
                    found.append(("lelib-call", f"import {a.name}"))
                    lelib_names.add((a.asname or a.name).split(".")[0])
        elif isinstance(node, ast.ImportFrom) and (node.module or "").split(".")[0] == "lelib":
            found.append(("lelib-call", f"from {node.module} import "
                                        + ", ".join(a.name for a in node.names)))
            lelib_names.update(a.asname or a.name for a in node.names)
        elif isinstance(node, ast.Call):
            f = node.func
            name = f.attr if isinstance(f, ast.Attribute) else f.id if isinstance(f, ast.Name) else ""
            if name in ("__import__", "exec", "eval", "compile", "import_module"):
                found.append(("lelib-call", f"dynamic code: {name}(…)"))
            if name in _FILE_CALLS:
                found.append(("file-read", f"{ast.unparse(node)[:80]}"))
        elif isinstance(node, ast.Constant) and isinstance(node.value, str) and _FILE_WORDS.search(node.value):
            found.append(("file-read", f"names a course file: {node.value[:60]!r}"))
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and node.attr in DYNAMICS_NAMES:
            base = node.value
            while isinstance(base, ast.Attribute):
                base = base.value
            if isinstance(base, ast.Name) and base.id in lelib_names | {"lelib"}:
                found.append(("lelib-call", ast.unparse(node)[:80]))
        elif isinstance(node, ast.Name) and node.id in lelib_names and node.id in DYNAMICS_NAMES:
            found.append(("lelib-call", node.id))
    seen, out = set(), []
    for k in found:
        if k not in seen:
            seen.add(k)
            out.append(k)
    return out


def answer_cell_flags(sources):
    """``lelib-call`` and ``file-read`` flags from ``{student: {cell: source}}``."""
    flags = []
    for student in sorted(sources):
        for cell, src in sorted(sources[student].items()):
            by = {}
            for kind, text in suspicious_calls(src):
                by.setdefault(kind, []).append(text)
            for kind, texts in by.items():
                flags.append(Flag(student, kind, cell, "; ".join(texts)))
    return flags


# =======================================================================================
# edited notebook metadata
# =======================================================================================
_FLAGS = ("grade", "solution", "locked", "task", "points")


def _graded_cells(nb):
    out = []
    for i, c in enumerate(nb.cells):
        md = (c.get("metadata") or {}).get("nbgrader") or {}
        if md.get("grade_id"):
            out.append((md["grade_id"], c, md))
    return out


def metadata_edits(student, released, submitted):
    """``metadata`` flags: ``released`` and ``submitted`` are notebooks (nbformat nodes) of the
    same assignment notebook — the release (what the student fetched) and the submission."""
    flags = []
    rel = {gid: (c, md) for gid, c, md in _graded_cells(released)}
    sub = _graded_cells(submitted)
    ids = [gid for gid, _, _ in sub]
    removed = [g for g in rel if g not in ids]
    if removed:
        flags.append(Flag(student, "metadata", ", ".join(removed), f"cells removed: {', '.join(removed)}"))
    dup = sorted({g for g in ids if ids.count(g) > 1})
    if dup:
        flags.append(Flag(student, "metadata", ", ".join(dup), f"cells duplicated: {', '.join(dup)}"))
    unknown = [g for g in dict.fromkeys(ids) if g not in rel]
    if unknown:
        flags.append(Flag(student, "metadata", ", ".join(unknown),
                          f"grade ids not in the release (changed or added): {', '.join(unknown)}"))
    for gid, c, md in sub:
        if gid not in rel:
            continue
        rc, rmd = rel[gid]
        changed = [k for k in _FLAGS if rmd.get(k) != md.get(k)]
        if c.get("cell_type") != rc.get("cell_type"):
            changed.append("cell type")
        if changed:
            flags.append(Flag(student, "metadata", gid, f"{gid}: nbgrader metadata changed "
                                                        f"({', '.join(changed)})"))
        elif rmd.get("locked") and (c.get("source") or "") != (rc.get("source") or ""):
            flags.append(Flag(student, "metadata", gid, f"{gid}: the locked cell's text was edited"))
    return flags


# =======================================================================================
# the report
# =======================================================================================
@dataclass
class IntegrityReport:
    """Every flag of an assignment's run of ``lelib grade``."""

    assignment: str
    flags: list = field(default_factory=list)
    students: list = field(default_factory=list)      # every student looked at

    def by_student(self):
        out = {}
        for f in self.flags:
            out.setdefault(f.student, []).append(f)
        return out

    def csv_text(self):
        buf = io.StringIO()
        w = csv.writer(buf)
        w.writerow(["student", "kind", "where", "detail", "others"])
        for f in sorted(self.flags, key=lambda f: (f.student, list(KINDS).index(f.kind), f.where)):
            w.writerow(f.row())
        return buf.getvalue()

    def html_text(self):
        e = html.escape
        by = self.by_student()
        parts = [f"<!doctype html><html><head><meta charset='utf-8'>"
                 f"<title>Integrity report — {e(self.assignment)}</title>"
                 "<style>body{font-family:sans-serif;max-width:60em;margin:2em auto}"
                 "table{border-collapse:collapse}td,th{border:1px solid #bbb;padding:.3em .6em;"
                 "vertical-align:top}th{background:#eee}.k{white-space:nowrap}</style></head><body>",
                 f"<h1>Integrity report — {e(self.assignment)}</h1>",
                 "<p><b>These are flags for a person to look at. No score was changed.</b> "
                 f"{len(self.flags)} flag(s) for {len(by)} of {len(self.students) or len(by)} "
                 "student(s).</p><h2>What the flags mean</h2><ul>"]
        parts += [f"<li><b>{e(k)}</b> — {e(v)}</li>" for k, v in KINDS.items()]
        parts.append("</ul>")
        if not self.flags:
            parts.append("<p>Nothing to look at.</p>")
        for s in sorted(by):
            parts.append(f"<h2>{e(s)}</h2><table><tr><th>kind</th><th>where</th><th>detail</th></tr>")
            for f in sorted(by[s], key=lambda f: (list(KINDS).index(f.kind), f.where)):
                parts.append(f"<tr><td class='k'>{e(f.kind)}</td><td>{e(f.where)}</td>"
                             f"<td>{e(f.detail)}</td></tr>")
            parts.append("</table>")
        parts.append("</body></html>")
        return "\n".join(parts) + "\n"

    def write(self, directory):
        """Write ``integrity-<assignment>.csv`` and ``.html`` into ``directory``; returns both
        paths."""
        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        out = []
        for ext, text in (("csv", self.csv_text()), ("html", self.html_text())):
            p = d / f"integrity-{self.assignment}.{ext}"
            p.write_text(text, encoding="utf-8")
            out.append(p)
        return tuple(out)
