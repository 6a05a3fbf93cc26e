"""Extremum analysis of the coefficients m_ij, s_ij, k_ih (section 3 of the paper).

Every coefficient is a trace ``c = Σ_k tr(∂^α A_0,k H_k (∂^β A_0,k)ᵀ)`` with the multisets
``α = {i}`` and ``β = {j}`` (m_ij, eq. (2)), ``{j, j}`` (s_ij, eq. (3)) or ``{l, t}``
(k_ih, eq. (4)).  Differentiating by q_s inserts one more ``D_s`` in one factor or the
other (D-insertion), so with ``T(α, β) = Σ_k tr(∂^α A_0,k H_k (∂^β A_0,k)ᵀ)``

* gradient, eqs. (12)–(14): ``∂c/∂q_s = T(α+s, β) + T(α, β+s)``;
* Hessian, eqs. (15)–(17): ``∂²c/∂q_p∂q_q = T(α+p+q, β) + T(α+p, β+q) + T(α+q, β+p)
  + T(α, β+p+q)`` — four traces with derivatives of A_0,k up to the fourth order.

A term vanishes when any index exceeds k (section 2), so the sum over links starts at
the largest index.  Numerically ``∂^σ A_0,k = Δ_σ1 … Δ_σr A_0,k`` (σ sorted) with the
base-frame twists Δ of :func:`lelib.kinematics.twists`, and the links are summed first
(``W̄_m = Σ_{k≥m} A_0,k H_k A_0,kᵀ``), batched over configurations.  Symbolically the
same traces use the frame-k twists ``E_i`` of :func:`lelib.kinematics.body_twists`.
Gravity coefficients ``QG_i = Σ_k g̃ᵀ ∂A_0,k/∂q_i H_k e_4`` are handled alike.

Then: Newton's method on ``∇c = 0`` (the paper's ``∇²f Δx = −∇f``) with a line search, a
box of joint values and a clear report when it fails (:func:`newton`); classification
by the Hessian's eigenvalues (:func:`classify`); a grid-then-Newton search over a box
(:func:`find_extrema`); symbolic critical points by ``sympy.solve``
(:func:`critical_points_symbolic`); and the surfaces of Figs. 12–15 (:func:`surface`).

Examples
--------
>>> import lelib
>>> arm = lelib.load_model('paper-3dof').numeric()
>>> r = newton(arm, 'm11', [0, 0.0, 3.0], joints=(2, 3))
>>> r.kind, r.x.round(9).tolist()        # q2* = −m3 (l2 − l3)/(m2 + m3), q3* = π
('minimum', [-0.016666667, 3.141592654])
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, field
import numpy as np
import sympy as sp

from .. import _numeric
from .._symbolic import tidy, trace_abt
from .._validate import as_q, check_joints, numeric_path, require_numeric, symbolic_q
from ..i18n import N_, gettext as _, ngettext
from ..kinematics import body_twists, A as _A
from ..notation import Coefficient, pair_of, parse_sum

__all__ = ["value", "gradient", "hessian", "derivatives", "Derivatives", "classify", "newton", "find_extrema",
           "critical_points_symbolic", "surface", "ExtremumResult", "ExtremaSearch", "KINDS"]

KINDS = ("minimum", "maximum", "saddle", "degenerate")
#: what a reader calls a critical point of each class (messages: said with ``_``)
KIND_LABEL = {"minimum": N_("minimum"), "maximum": N_("maximum"), "saddle": N_("saddle"),
              "degenerate": N_("degenerate")}


# =======================================================================================
# names, joints
# =======================================================================================
def _terms(model, name):
    """A coefficient name, or a sum 'm211+m311', as a list of parsed Coefficients."""
    return parse_sum(name, model.n)


def _multisets(model, c: Coefficient):
    """(α, β) of the trace form (0-based joint indices), or (α, None) for gravity."""
    i = c.i - 1
    if c.kind == "QG":
        return (i,), None
    if c.kind == "m":
        return (i,), (c.j - 1,)
    if c.kind == "s":
        return (i,), (c.j - 1, c.j - 1)
    l, t = pair_of(model.n, c.j)
    return (i,), (l - 1, t - 1)


def _add(sigma, *extra):
    return tuple(sorted(sigma + tuple(extra)))


# =======================================================================================
# numeric evaluation by D-insertion (batched)
# =======================================================================================
class _Numeric:
    """Products of twists ``Δ_σ`` and link sums ``W̄_m`` at a batch of configurations."""

    def __init__(self, model, q):
        ch = _numeric.chain(model, q)
        self.N, self.n = q.shape
        self.A, self.Dl = ch.A, ch.Delta
        self.H = model.arrays.H
        self.g = np.append(model.arrays.gravity, 0.0)
        self._P = {(): None}
        self._W = None

    def P(self, sigma):
        """``Δ_σ1 Δ_σ2 … Δ_σr`` (σ sorted ascending); None is the identity."""
        if sigma not in self._P:
            rest = self.P(sigma[1:])
            D = self.Dl[:, sigma[0]]
            self._P[sigma] = D if rest is None else D @ rest
        return self._P[sigma]

    def _links(self):
        if self._W is None:
            W, Wb = _numeric.base_inertias(self.A, self.H)                        # W_k, W̄_m
            c = W[..., 3]                                                 # A_0,k H_k e4
            self._W = (W, Wb, c)
        return self._W

    def _mass(self, m, link):
        W, Wb = self._links()[:2]
        if link is None:
            return Wb[:, m]
        return W[:, link] if m <= link else None

    def T(self, alpha, beta, link):
        """``Σ_k tr(Δ_α A_0,k H_k A_0,kᵀ Δ_βᵀ)`` over k ≥ max(α ∪ β) (or only k = link)."""
        Wm = self._mass(max(alpha + beta), link)
        if Wm is None:
            return np.zeros(self.N)
        # α and β are never empty for m, s, k: tr(X W Yᵀ) = Σ (X W) ∘ Y
        return np.einsum("nab,nab->n", self.P(alpha) @ Wm, self.P(beta))

    def G(self, alpha, link):
        """``Σ_k g̃ᵀ Δ_α A_0,k H_k e4`` over k ≥ max α (or only k = link)."""
        c = self._links()[2]
        m = max(alpha)
        if link is None:
            cm = c[:, m:].sum(axis=1)
        elif m <= link:
            cm = c[:, link]
        else:
            return np.zeros(self.N)
        return np.einsum("a,nab,nb->n", self.g, self.P(alpha), cm)


def _numeric_derivs(model, name, qa, order, js):
    ev = _Numeric(model, qa)
    N, d = qa.shape[0], len(js)
    val = np.zeros(N)
    grad = np.zeros((N, d)) if order >= 1 else None
    hess = np.zeros((N, d, d)) if order >= 2 else None
    for c in _terms(model, name):
        alpha, beta = _multisets(model, c)
        link = None if c.link is None else c.link - 1
        if beta is None:      # gravity: only one factor to differentiate
            val += ev.G(alpha, link)
            for u, s in enumerate(js if order >= 1 else []):
                grad[:, u] += ev.G(_add(alpha, s), link)
                if order >= 2:
                    for w in range(u, d):
                        hess[:, u, w] += ev.G(_add(alpha, s, js[w]), link)
            continue
        T = lambda a, b: ev.T(a, b, link)
        val += T(alpha, beta)
        if order >= 1:
            for u, s in enumerate(js):
                grad[:, u] += T(_add(alpha, s), beta) + T(alpha, _add(beta, s))
        if order >= 2:
            for u, p in enumerate(js):
                for w in range(u, d):
                    r = js[w]
                    hess[:, u, w] += (T(_add(alpha, p, r), beta) + T(_add(alpha, p), _add(beta, r))
                                      + T(_add(alpha, r), _add(beta, p)) + T(alpha, _add(beta, p, r)))
    if order >= 2:
        iu = np.triu_indices(d, 1)
        hess[:, iu[1], iu[0]] = hess[:, iu[0], iu[1]]
    return val, grad, hess


# =======================================================================================
# symbolic evaluation by D-insertion
# =======================================================================================
def _sym_derivs(model, name, q, order, js):
    qs = symbolic_q(model, q)
    n = model.n
    E = {}
    Aks = {}

    def Ek(k):
        if k not in E:
            E[k] = body_twists(model, k + 1, qs)
        return E[k]

    def P(k, sigma):
        M = sp.eye(4)
        for i in sigma:
            M = M * Ek(k)[i]
        return M

    def T(a, b, link):
        m = max(a + b)
        ks = range(m, n) if link is None else ([link] if m <= link else [])
        out = sp.Integer(0)
        for k in ks:
            H = model.links[k].body.H
            out += trace_abt(P(k, a) * H, P(k, b))
        return sp.expand(out)

    g4 = sp.Matrix(list(model.gravity) + [0])

    def G(a, link):
        m = max(a)
        ks = range(m, n) if link is None else ([link] if m <= link else [])
        out = sp.Integer(0)
        for k in ks:
            if k not in Aks:
                Aks[k] = _A(model, k + 1, qs)
            out += (g4.T * Aks[k] * P(k, a) * model.links[k].body.H[:, 3])[0, 0]
        return sp.expand(out)

    d = len(js)
    val = sp.Integer(0)
    grad = sp.zeros(d, 1)
    hess = sp.zeros(d, d)
    for c in _terms(model, name):
        alpha, beta = _multisets(model, c)
        link = None if c.link is None else c.link - 1
        if beta is None:
            val += G(alpha, link)
            for u, s in enumerate(js if order >= 1 else []):
                grad[u] += G(_add(alpha, s), link)
                if order >= 2:
                    for w in range(u, d):
                        hess[u, w] += G(_add(alpha, s, js[w]), link)
            continue
        val += T(alpha, beta, link)
        for u, s in enumerate(js if order >= 1 else []):
            grad[u] += T(_add(alpha, s), beta, link) + T(alpha, _add(beta, s), link)
            if order >= 2:
                for w in range(u, d):
                    r = js[w]
                    hess[u, w] += (T(_add(alpha, s, r), beta, link) + T(_add(alpha, s), _add(beta, r), link)
                                   + T(_add(alpha, r), _add(beta, s), link)
                                   + T(alpha, _add(beta, s, r), link))
    for u in range(d):
        for w in range(u + 1, d):
            hess[w, u] = hess[u, w]
    return tidy(val), grad.applyfunc(tidy), hess.applyfunc(tidy)


@dataclass(frozen=True, eq=False)
class Derivatives:
    """A coefficient's ``value``, ``gradient`` (12)–(14) and ``hessian`` (15)–(17).

    Numeric: value (N,) or a float, gradient (…, d), Hessian (…, d, d); symbolic:
    an expression, a d×1 and a d×d Matrix.  Orders not asked for are None.
    """

    value: object
    gradient: object = None
    hessian: object = None


def derivatives(model, name, q=None, *, order=2, joints=None):
    """Value, gradient (12)–(14) and Hessian (15)–(17) of a coefficient in one pass.

    Parameters
    ----------
    model : Model (numeric for numeric q)
    name : ``'m311'``, ``'m11'``, ``'s31'``, ``'k312'``, ``'QG3'`` or a sum ``'m211+m311'``
    q : None (symbolic, in ``model.q``) or numbers (n,) / (N, n)
    order : 0, 1 or 2
    joints : the variables (1-based), default all; the others stay at their values in q

    Returns
    -------
    Derivatives
        ``value`` ((N,) / scalar / expression), ``gradient`` ((…, d) / d×1 Matrix) and
        ``hessian`` ((…, d, d) / d×d Matrix), d = len(joints).
    """
    if order not in (0, 1, 2):
        raise ValueError(_("order: expected 0, 1 or 2, got {value}").format(value=repr(order)))
    js = check_joints(model, joints)
    if numeric_path(model, q):
        qa, one = as_q(model, q)
        v, g, h = _numeric_derivs(model, name, qa, order, js)
        if one:
            v = float(v[0])
            g = None if g is None else g[0]
            h = None if h is None else h[0]
        return Derivatives(v, g, h)
    v, g, h = _sym_derivs(model, name, q, order, js)
    return Derivatives(v, g if order >= 1 else None, h if order >= 2 else None)


def value(model, name, q=None):
    """The coefficient itself, eqs. (2)–(4), as the trace ``T(α, β)`` (equals :func:`lelib.coefficient`)."""
    return derivatives(model, name, q, order=0).value


def gradient(model, name, q=None, *, joints=None):
    """Gradient of a coefficient by D-insertion — eqs. (12)–(14).

    ``∂m_ij/∂q_s = Σ_k tr(∂A_0,k/∂q_i H_k ∂²A_0,kᵀ/∂q_j∂q_s + ∂A_0,k/∂q_j H_k ∂²A_0,kᵀ/∂q_i∂q_s)``
    and likewise for s_ij, k_ih.  Numeric (…, d) or a symbolic d×1 Matrix.

    >>> import lelib
    >>> arm = lelib.load_model('paper-3dof')
    >>> gradient(arm, 'm311', joints=(2,)).T        # ∂/∂q2 of m3 (l2 + q2 + l3 cos q3)²
    Matrix([[2*m3*(l2 + l3*cos(q3) + q2)]])
    """
    return derivatives(model, name, q, order=1, joints=joints).gradient


def hessian(model, name, q=None, *, joints=None):
    """Hessian of a coefficient by D-insertion — the quadratic form of eqs. (15)–(17).

    Four trace terms, with derivatives of A_0,k up to the fourth order (s_ij, k_ih).
    Numeric (…, d, d) or a symbolic d×d Matrix.

    >>> import lelib, numpy as np
    >>> arm = lelib.load_model('paper-3dof').numeric()
    >>> hessian(arm, 's331', [0.0, -0.05, np.pi], joints=(2, 3)).round(12).tolist()  # ±m3 l3
    [[0.0, -0.5], [-0.5, 0.0]]
    """
    return derivatives(model, name, q, order=2, joints=joints).hessian


# =======================================================================================
# classification, Newton's method
# =======================================================================================
def classify(hess, *, rtol=1e-7, atol=1e-12):
    """Kind of a critical point from the Hessian's eigenvalues (sufficient condition, (15)–(17)).

    ``'minimum'`` (all > tol), ``'maximum'`` (all < −tol), ``'saddle'`` (some > tol and some
    < −tol), else ``'degenerate'`` (some |λ| ≤ tol: the second differential is not
    sign-definite and higher ones decide).  ``tol = max(atol, rtol · max|λ|)``.
    A stack (…, d, d) gives an array of strings.

    >>> classify(np.diag([2.0, -1.0])), classify(np.diag([2.0, 0.0]))
    ('saddle', 'degenerate')
    """
    try:
        Hm = np.asarray(hess, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(_("hessian: expected a square matrix of numbers (…, d, d), got {value}").format(
            value=repr(hess))) from None
    if Hm.ndim < 2 or Hm.shape[-1] != Hm.shape[-2]:
        raise ValueError(_("hessian: expected a square matrix (…, d, d), got shape {shape}").format(shape=Hm.shape))
    lam = np.linalg.eigvalsh(0.5 * (Hm + np.swapaxes(Hm, -1, -2)))
    tol = np.maximum(atol, rtol * np.abs(lam).max(axis=-1, keepdims=True))
    pos, neg = (lam > tol).any(-1), (lam < -tol).any(-1)
    allpos, allneg = (lam > tol).all(-1), (lam < -tol).all(-1)
    out = np.where(pos & neg, "saddle", np.where(allpos, "minimum",
                                                  np.where(allneg, "maximum", "degenerate")))
    return str(out) if out.ndim == 0 else out


@dataclass(eq=False)
class ExtremumResult:
    """The outcome of Newton's method from one start.

    ``q`` the full configuration (n,), ``x`` the free variables (values of ``joints``,
    1-based), ``value``, ``gradient``, ``hessian``, ``eigenvalues``, ``kind`` (one of
    :data:`KINDS`, or None when not converged), ``converged``, ``status``
    (``'converged'``, ``'boundary'`` — stopped on the box with the gradient pointing out,
    ``'stalled'`` — the line search found no decrease of |∇c|, ``'max_iter'``),
    ``iterations`` and a one-line ``message``.
    """

    name: str
    joints: list
    q: np.ndarray
    x: np.ndarray
    value: float
    gradient: np.ndarray
    hessian: np.ndarray
    eigenvalues: np.ndarray
    kind: str | None
    converged: bool
    status: str
    iterations: int
    message: str

    def to_dict(self):
        """JSON-friendly dict (lists of floats)."""
        d = asdict(self)
        for k in ("q", "x", "gradient", "hessian", "eigenvalues"):
            d[k] = np.asarray(d[k]).tolist()
        return d


def _box(box, d, js, model):
    if box is None:
        return np.full(d, -np.inf), np.full(d, np.inf)
    try:
        B = np.asarray(box, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(_("box: expected one (low, high) pair per free joint, e.g. "
                          "[(-0.2, 0.2), (-1.57, 4.71)]")) from None
    if B.shape != (d, 2):
        raise ValueError(ngettext("box: expected {d} (low, high) pair for joints {joints}, got shape {shape}",
                                  "box: expected {d} (low, high) pairs for joints {joints}, got shape {shape}",
                                  d).format(d=d, joints=[j + 1 for j in js], shape=B.shape))
    if np.isnan(B).any():
        raise ValueError(_("box: bounds must be numbers (use ±inf for no bound)"))
    bad = np.flatnonzero(B[:, 0] >= B[:, 1])
    if bad.size:
        u = int(bad[0])
        raise ValueError(_("box: joint q{j} has low {low:g} >= high {high:g}; give each pair as (low, high) "
                           "with low < high").format(j=js[u] + 1, low=B[u, 0], high=B[u, 1]))
    return B[:, 0], B[:, 1]


def _newton_batch(model, name, Q, js, lo, hi, *, gtol, xtol, max_iter):
    """Safeguarded Newton on ∇c = 0 for C starts at once (C, n) -> arrays of results."""
    C, d = Q.shape[0], len(js)
    Q = Q.copy()
    Q[:, js] = np.clip(Q[:, js], lo, hi)
    status = np.array(["max_iter"] * C, dtype=object)
    active = np.ones(C, bool)
    iters = np.zeros(C, int)
    v, g, H = _numeric_derivs(model, name, Q, 2, js)
    phi = 0.5 * (g ** 2).sum(-1)
    # the size of the function near the start: |c|, its curvature, its slope
    scale = np.maximum.reduce([np.abs(v), np.abs(H).max(axis=(1, 2)), np.abs(g).max(-1)]) + 1e-300
    for _step in range(int(max_iter)):
        small = np.abs(g).max(-1) <= gtol * scale
        status[active & small] = "converged"
        active &= ~small
        if not active.any():
            break
        a = np.flatnonzero(active)
        iters[a] += 1
        step = -np.einsum("nij,nj->ni", np.linalg.pinv(H[a], rcond=1e-13), g[a])   # ∇²c Δx = −∇c
        x0 = Q[a][:, js]
        t = np.ones(a.size)
        accepted = np.zeros(a.size, bool)
        newQ, newv, newg, newH = Q[a].copy(), v[a].copy(), g[a].copy(), H[a].copy()
        for _ls in range(40):                     # backtracking on φ = ½|∇c|²
            todo = np.flatnonzero(~accepted)
            if not todo.size:
                break
            trial = Q[a][todo].copy()
            trial[:, js] = np.clip(x0[todo] + t[todo, None] * step[todo], lo, hi)
            tv, tg, tH = _numeric_derivs(model, name, trial, 2, js)
            tphi = 0.5 * (tg ** 2).sum(-1)
            ok = tphi <= phi[a][todo] * (1 - 2e-4 * t[todo])
            w = todo[ok]
            newQ[w], newv[w], newg[w], newH[w] = trial[ok], tv[ok], tg[ok], tH[ok]
            accepted[w] = True
            t[todo[~ok]] *= 0.5
        moved = np.abs(newQ[:, js] - x0).max(-1)
        Q[a], v[a], g[a], H[a] = newQ, newv, newg, newH
        phi[a] = 0.5 * (g[a] ** 2).sum(-1)
        stalled = ~accepted
        # a step clipped by the box that goes nowhere: the critical point lies outside
        on_bound = ((np.isclose(Q[a][:, js], lo) | np.isclose(Q[a][:, js], hi)).any(-1)
                    & (moved <= xtol * (1 + np.abs(x0).max(-1))))
        status[a[stalled & on_bound]] = "boundary"
        status[a[stalled & ~on_bound]] = "stalled"
        status[a[accepted & on_bound]] = "boundary"
        tiny = accepted & ~on_bound & (moved <= xtol * (1 + np.abs(x0).max(-1)))
        conv = tiny & (np.abs(g[a]).max(-1) <= 1e3 * gtol * scale[a])
        status[a[conv]] = "converged"
        done = stalled | on_bound | conv
        active[a[done]] = False
    small = np.abs(g).max(-1) <= gtol * scale
    status[(status != "converged") & small & ~(status == "boundary")] = "converged"
    return Q, v, g, H, status, iters


def _results(model, name, js, Q, v, g, H, status, iters, lo, hi, rtol):
    out = []
    lam = np.linalg.eigvalsh(0.5 * (H + np.swapaxes(H, 1, 2)))
    kinds = classify(H, rtol=rtol) if len(Q) else []
    for c in range(len(Q)):
        ok = status[c] == "converged"
        x = Q[c, js]
        on_edge = bool((np.isclose(x, lo) | np.isclose(x, hi)).any())
        where = ", ".join(f"q{j + 1} = {Q[c, j]:.6g}" for j in js)
        grad = np.abs(g[c]).max()
        if ok:                           # said in the reader's language (lelib.i18n)
            msg = _("{name}: {kind} at {where}, {name} = {value:.6g}").format(
                name=name, kind=_(KIND_LABEL[str(kinds[c])]), where=where, value=v[c])
            if on_edge:
                msg += _(" (on the box's edge)")
        elif status[c] == "boundary":
            msg = _("{name}: no critical point — Newton left the box at {where} (|∇{name}| = {grad:.3g}); "
                    "the extremum over the box is on its edge").format(name=name, where=where, grad=grad)
        elif status[c] == "stalled":
            msg = _("{name}: Newton stalled at {where}: the line search finds no decrease of |∇{name}| = "
                    "{grad:.3g}; try another start").format(name=name, where=where, grad=grad)
        else:
            msg = _("{name}: Newton did not converge in {n} iterations (|∇{name}| = {grad:.3g} at {where}); "
                    "raise max_iter or try another start").format(name=name, n=iters[c], grad=grad, where=where)
        out.append(ExtremumResult(name, [j + 1 for j in js], Q[c].copy(), x.copy(), float(v[c]),
                                  g[c].copy(), H[c].copy(), lam[c].copy(),
                                  str(kinds[c]) if ok else None, bool(ok), str(status[c]),
                                  int(iters[c]), msg))
    return out


def newton(model, name, q0, *, joints=None, box=None, tol=1e-12, xtol=1e-13, max_iter=100,
           rtol_classify=1e-7):
    """Newton's method for a critical point of a coefficient (section 3), with safeguards.

    Iterates the paper's ``∇²c(x) Δx = −∇c(x)``, ``x ← x + t Δx`` (pseudo-inverse when
    the Hessian is singular) with backtracking on ``½|∇c|²`` (the Newton direction always
    decreases it), projected onto ``box``.  Stops when ``|∇c|∞ ≤ tol · scale``
    (scale: |c| or the Hessian's size), when it stalls, leaves the box or hits
    ``max_iter`` — and says which in ``message``.  The point is then classified by
    :func:`classify`.

    Parameters
    ----------
    model : numeric Model
    name : coefficient name (``'m11'``, ``'s331'``, ``'k12'``, ``'QG3'`` …)
    q0 : full start configuration (n,) — or (C, n) for C starts at once (a list back)
    joints : free variables (1-based), default all; the others stay at q0's values
    box : ``[(low, high), …]`` one pair per free joint (joint limits), default unbounded

    Returns
    -------
    ExtremumResult (or a list for a batch of starts)

    >>> import lelib
    >>> arm = lelib.load_model('paper-3dof').numeric()
    >>> newton(arm, 's31', [0, -0.5, 0.2], joints=(2, 3)).kind   # s31 = m3 l3 r sin q3
    'saddle'
    """
    require_numeric(model, _("Newton's method"))
    _terms(model, name)
    js = check_joints(model, joints)
    Q, one = as_q(model, q0, "q0")
    lo, hi = _box(box, len(js), js, model)
    r = _newton_batch(model, name, Q, js, lo, hi, gtol=tol, xtol=xtol, max_iter=max_iter)
    res = _results(model, name, js, *r, lo, hi, rtol_classify)
    return res[0] if one else res


# =======================================================================================
# global search over a box
# =======================================================================================
@dataclass(eq=False)
class ExtremaSearch:
    """All distinct critical points found in a box, with their class.

    ``critical`` lists every converged, distinct point inside the box (any class);
    ``extrema`` only the minima and maxima; ``grid_min``/``grid_max`` the smallest and
    largest values on the search grid (possibly on the box's edge) as ``(q, value)``;
    ``constant`` is True when the coefficient does not vary over the box;
    ``independent`` lists free joints it does not depend on (the critical points are then
    those of the remaining joints, with these held at ``q_fixed``);
    ``failed`` counts the starts that did not converge (see ``messages``).
    """

    name: str
    joints: list
    box: list
    critical: list = field(default_factory=list)
    grid_min: tuple = None
    grid_max: tuple = None
    constant: bool = False
    independent: list = field(default_factory=list)
    failed: int = 0
    messages: list = field(default_factory=list)

    @property
    def extrema(self):
        return [r for r in self.critical if r.kind in ("minimum", "maximum")]

    def to_dict(self):
        return dict(name=self.name, joints=self.joints, box=self.box, constant=self.constant,
                    independent=self.independent,
                    critical=[r.to_dict() for r in self.critical],
                    grid_min=dict(q=self.grid_min[0].tolist(), value=self.grid_min[1]),
                    grid_max=dict(q=self.grid_max[0].tolist(), value=self.grid_max[1]),
                    failed=self.failed)


def _grid(lo, hi, points):
    axes = [np.linspace(a, b, points) for a, b in zip(lo, hi)]
    mesh = np.meshgrid(*axes, indexing="ij")
    return axes, np.stack([m.ravel() for m in mesh], -1)


def _local_minima(F):
    """Boolean mask of grid points where F is ≤ all axis neighbours."""
    mask = np.ones(F.shape, bool)
    for ax in range(F.ndim):
        for sh in (1, -1):
            nb = np.roll(F, sh, axis=ax)
            edge = [slice(None)] * F.ndim
            edge[ax] = 0 if sh == 1 else -1
            nb[tuple(edge)] = np.inf
            mask &= F <= nb
    return mask


def find_extrema(model, name, box, *, joints=None, q_fixed=None, grid=None, tol=1e-12,
                 max_candidates=400, rtol_classify=1e-7):
    """Every distinct critical point of a coefficient in a box: grid search, then Newton polish.

    The squared gradient norm is evaluated on a grid (batched), its local minima start
    :func:`newton` (batched, projected onto the box), converged points are merged when
    closer than ``1e-6`` of the box size and classified.

    Parameters
    ----------
    box : ``[(low, high), …]`` one pair per free joint (finite)
    joints : free joints (1-based), default all
    q_fixed : values of the other joints (n,), default zeros
    grid : points per axis (default 61 for one or two joints, 21 for three, else 9)

    Returns
    -------
    ExtremaSearch

    >>> import lelib, numpy as np
    >>> arm = lelib.load_model('paper-3dof').numeric()
    >>> res = find_extrema(arm, 'm11', [(-0.3, 0.3), (-np.pi / 2, 3 * np.pi / 2)], joints=(2, 3))
    >>> [(r.kind, (r.x.round(6) + 0.0).tolist()) for r in res.critical]
    [('saddle', [-0.183333, 0.0]), ('minimum', [-0.016667, 3.141593])]
    """
    require_numeric(model, _("the extremum search"))
    _terms(model, name)
    js = check_joints(model, joints)
    d = len(js)
    lo, hi = _box(box, d, js, model)
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
        raise ValueError(_("box: a global search needs finite bounds for every free joint"))
    base = np.zeros(model.n) if q_fixed is None else as_q(model, q_fixed, "q_fixed")[0][0]
    if grid is None:
        grid = 61 if d <= 2 else (21 if d == 3 else 9)
    if isinstance(grid, bool) or not isinstance(grid, (int, np.integer)) or grid < 3:
        raise ValueError(_("grid: expected an integer >= 3 points per axis, got {value}").format(value=repr(grid)))
    axes, X = _grid(lo, hi, int(grid))
    Q = np.broadcast_to(base, (X.shape[0], model.n)).copy()
    Q[:, js] = X
    v, g, _hess = _numeric_derivs(model, name, Q, 1, js)
    res = ExtremaSearch(name, [j + 1 for j in js], np.stack([lo, hi], -1).tolist())
    imin, imax = int(np.argmin(v)), int(np.argmax(v))
    res.grid_min, res.grid_max = (Q[imin].copy(), float(v[imin])), (Q[imax].copy(), float(v[imax]))
    span = float(v.max() - v.min())
    gn = np.abs(g).max(-1)
    if span <= 1e-12 * (1 + np.abs(v).max()) and gn.max() <= 1e-12 * (1 + np.abs(v).max()):
        res.constant = True
        res.messages.append(_("{name} is constant ({value:.6g}) over the box: no isolated extremum").format(
            name=name, value=v[0]))
        return res
    # a joint the coefficient does not depend on (∂c/∂q_u ≡ 0 on the grid) would make every
    # critical point degenerate: search over the others and say so
    flat = np.abs(g).max(0) <= 1e-12 * (1 + np.abs(v).max())
    if flat.any():
        res.independent = [js[u] + 1 for u in np.flatnonzero(flat)]
        res.messages.append(_("{name} does not depend on {joints}; critical points are searched over the other "
                              "joints").format(name=name, joints=", ".join(f"q{j}" for j in res.independent)))
        keep = np.flatnonzero(~flat)
        sub = find_extrema(model, name, np.stack([lo[keep], hi[keep]], -1), joints=[js[u] + 1 for u in keep],
                           q_fixed=base, grid=grid, tol=tol, max_candidates=max_candidates,
                           rtol_classify=rtol_classify)
        res.critical, res.failed = sub.critical, sub.failed
        res.messages += sub.messages
        return res
    F = (g ** 2).sum(-1).reshape((int(grid),) * d)
    cand = np.flatnonzero(_local_minima(F).ravel())
    if cand.size > max_candidates:
        cand = cand[np.argsort(F.ravel()[cand])[:max_candidates]]
    r = _newton_batch(model, name, Q[cand], js, lo, hi, gtol=tol, xtol=1e-13, max_iter=100)
    found = _results(model, name, js, *r, lo, hi, rtol_classify)
    size = np.maximum(hi - lo, 1e-300)
    kept = []
    for f in found:
        if not f.converged:
            if f.status != "boundary":
                res.failed += 1
                res.messages.append(f.message)
            continue
        if any(np.abs((f.x - k.x) / size).max() < 1e-6 for k in kept):
            continue
        kept.append(f)
    kept.sort(key=lambda f: tuple(f.x))
    res.critical = kept
    return res


# =======================================================================================
# symbolic critical points
# =======================================================================================
def critical_points_symbolic(model, name, *, joints=None, values=None):
    """Critical points ``∇c = 0`` (eq. (11)) solved by ``sympy.solve`` where it can.

    The gradient is the symbolic D-insertion form (12)–(14).  Each solution is a dict
    ``{'point': {q_s: expr}, 'hessian': Matrix, 'kind': str | None}``; ``kind`` is
    decided when ``values`` (parameter values, e.g. the model's defaults) make the
    Hessian numeric; solutions that are not real for those values are dropped.  sympy
    returns principal solutions only (add multiples of 2π for revolute joints).

    >>> import lelib
    >>> arm = lelib.load_model('paper-3dof')
    >>> [s['point'] for s in critical_points_symbolic(arm, 's31', joints=(2, 3))]
    [{q2: -l2 - l3, q3: 0}, {q2: -l2 + l3, q3: pi}]
    """
    js = check_joints(model, joints)
    qs = [model.q[j] for j in js]
    d = _sym_derivs(model, name, None, 2, js)
    grad, hess = d[1], d[2]
    if all(e == 0 for e in grad):
        raise ValueError(_("{name}: the gradient in {joints} is identically zero (the coefficient does not "
                           "depend on these joints)").format(name=name, joints=[str(s) for s in qs]))
    try:
        sols = sp.solve(list(grad), qs, dict=True)
    except NotImplementedError as e:
        raise ValueError(_("{name}: sympy cannot solve ∇{name} = 0 in closed form ({error}); use "
                           "find_extrema() for a numeric search").format(name=name, error=e)) from None
    subs = {}
    if values is not None:
        for k, val in dict(values).items():
            s = k if isinstance(k, sp.Symbol) else next((p for p in model.parameters if p.name == k), None)
            if s is None:
                raise ValueError(_("values: {value} is not a parameter of model {model}").format(
                    value=repr(k), model=repr(model.name)))
            subs[s] = val
    out = []
    for sol in sols:
        if any(s not in sol for s in qs):
            # a curve of critical points: keep it, it is degenerate by nature
            out.append(dict(point=sol, hessian=None, kind="degenerate"))
            continue
        Hs = hess.subs(sol)
        kind = None
        vals = [sp.sympify(sol[s]).subs(subs) for s in qs]
        if all(not v.free_symbols for v in vals):
            if any(abs(complex(sp.N(v)).imag) > 1e-12 for v in vals):
                continue                          # not real for these parameter values
            Hn = Hs.subs(subs)
            if not Hn.free_symbols:
                kind = classify(np.array(Hn.evalf().tolist(), dtype=float))
        out.append(dict(point=sol, hessian=Hs, kind=kind))
    return out


# =======================================================================================
# surfaces (Figs. 12–15)
# =======================================================================================
def surface(model, name, box, *, joints=(2, 3), q_fixed=None, resolution=200):
    """A coefficient over a 2-D grid of two joints (Figs. 12–15): ``(X, Y, Z)`` (res × res).

    ``X`` holds the first joint's values, ``Y`` the second's (``indexing='xy'`` as
    matplotlib expects); the other joints stay at ``q_fixed`` (default zeros).  All
    ``resolution²`` configurations are evaluated in one batch.

    >>> import lelib
    >>> arm = lelib.load_model('paper-3dof').numeric()
    >>> X, Y, Z = surface(arm, 'm311', [(0, 0.2), (0, 1.0)], resolution=3)
    >>> round(float(Z[0, 0]), 6)                     # m3 (l2 + l3)² at q2 = 0, q3 = 0
    0.605
    """
    require_numeric(model, _("surfaces"))
    js = check_joints(model, joints)
    if len(js) != 2:
        raise ValueError(_("joints: a surface needs exactly two joints, got {joints}").format(
            joints=[j + 1 for j in js]))
    lo, hi = _box(box, 2, js, model)
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
        raise ValueError(_("box: a surface needs finite bounds"))
    if isinstance(resolution, bool) or not isinstance(resolution, (int, np.integer)) or resolution < 2:
        raise ValueError(_("resolution: expected an integer >= 2, got {value}").format(value=repr(resolution)))
    base = np.zeros(model.n) if q_fixed is None else as_q(model, q_fixed, "q_fixed")[0][0]
    x = np.linspace(lo[0], hi[0], int(resolution))
    y = np.linspace(lo[1], hi[1], int(resolution))
    X, Y = np.meshgrid(x, y)
    Q = np.broadcast_to(base, (X.size, model.n)).copy()
    Q[:, js[0]], Q[:, js[1]] = X.ravel(), Y.ravel()
    Z = _numeric_derivs(model, name, Q, 0, js)[0].reshape(X.shape)
    return X, Y, Z

