"""Squeal risk under uncertain inputs: the probability that a case squeals, the spread of its
level and frequency, and the Sobol indices of what drives them.

The inputs a track owner does not know to three digits (friction, angle of attack, contact
angle, damping) are given distributions, truncated to the field's valid range; a design of
samples (scrambled Sobol points, or pseudo-random ones) is pushed through the analytical
prediction in one batch (:func:`domain.prediction.predict`, in chunks), and the verdicts and
levels are summarised (docs/MODEL.md §11).

References
----------
.. [1] P. A. Meehan, "Prediction of wheel squeal noise under mode coupling",
   J. Sound Vib. 465 (2020) 115025 (the model sampled).
.. [2] A. Saltelli et al., "Variance based sensitivity analysis of model output. Design and
   estimator for the total sensitivity index", Comput. Phys. Commun. 181 (2010) 259–270
   (the design A, B, A_B^(i), the first-order estimator and Jansen's total estimator).
.. [3] E. B. Wilson, "Probable inference, the law of succession, and statistical
   inference", J. Am. Stat. Assoc. 22 (1927) 209–212 (the probability's interval).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray
from scipy import stats
from scipy.stats import qmc

from domain.arrays import Array
from domain.variation import VariedCase
from domain.wheel_modes import dominant_modes, mode_starts

Kind = Literal["uniform", "normal", "lognormal", "triangular"]
Method = Literal["sobol", "random"]
#: The normal quantile of a two-sided 95 % interval.
Z95 = 1.959963984540054


@dataclass(frozen=True)
class Distribution:
    """A distribution of one input, truncated to ``[low, high]`` (the field's valid range).

    Parameters by kind, in the field's unit: ``uniform`` (low, high), ``normal`` (mean, sd),
    ``lognormal`` (median, sigma: the sd of the logarithm), ``triangular`` (low, mode,
    high).

    Examples
    --------
    >>> d = Distribution("normal", (0.4, 0.1), low=0.0, high=0.45)
    >>> float(d.quantile(np.array([0.5]))[0]) < 0.4  # the median of what is left
    True
    """

    kind: Kind
    parameters: tuple[float, ...]
    low: float = -math.inf
    high: float = math.inf

    def _law(self) -> tuple[Any, tuple[float, ...], float, float]:
        """The scipy distribution with its shape parameters, loc and scale: called with
        them rather than frozen, since freezing one builds its docstring (about 1 ms, which
        a batch's thousand cases × fields paid three times each)."""
        p = self.parameters
        if self.kind == "uniform":
            return stats.uniform, (), p[0], p[1] - p[0]
        if self.kind == "normal":
            return stats.norm, (), p[0], p[1]
        if self.kind == "lognormal":
            return stats.lognorm, (p[1],), 0.0, p[0]
        return stats.triang, ((p[1] - p[0]) / (p[2] - p[0]),), p[0], p[2] - p[0]

    def _cdf(self, x: Any) -> Any:
        law, shape, loc, scale = self._law()
        return law.cdf(x, *shape, loc=loc, scale=scale)

    def mass(self) -> float:
        """The probability the untruncated distribution puts inside ``[low, high]``."""
        return float(self._cdf(self.high) - self._cdf(self.low))

    def quantile(self, u: Array) -> Array:
        """The values of unit samples ``u``: the inverse distribution function of the
        distribution truncated to ``[low, high]`` (``u`` mapped onto ``[F(low), F(high)]``),
        which keeps a low-discrepancy design's spread."""
        law, shape, loc, scale = self._law()
        lo, hi = self._cdf(self.low), self._cdf(self.high)
        q = lo + np.asarray(u) * (hi - lo)
        x: Array = np.clip(law.ppf(q, *shape, loc=loc, scale=scale), self.low, self.high)
        return x


def unit_design(samples: int, dimensions: int, seed: int, method: Method) -> tuple[Array, Array]:
    """Two independent unit designs A and B, each ``samples`` × ``dimensions``: the halves of
    one scrambled Sobol design of 2·dimensions (the first ``samples`` points of a power of
    two), or of pseudo-random numbers (numpy's PCG64 from ``seed``)."""
    if method == "sobol":
        points = qmc.Sobol(d=2 * dimensions, scramble=True, seed=seed)
        u = points.random_base2(max(1, math.ceil(math.log2(samples))))[:samples]
    else:
        u = np.random.default_rng(seed).random((samples, 2 * dimensions))
    return u[:, :dimensions], u[:, dimensions:]


@dataclass(frozen=True)
class SobolIndices:
    """First-order and total Sobol indices of one output, with 95 % intervals."""

    first_order: Array  #: S_i, one per input
    total: Array  #: S_Ti
    first_order_interval: Array  #: (inputs, 2)
    total_interval: Array  #: (inputs, 2)


def sobol_indices(f_a: Array, f_b: Array, f_ab: Array) -> SobolIndices:
    """First-order (Saltelli 2010, (b) of Table 2) and total (Jansen) Sobol indices.

    .. math::

        S_i = \\frac{\\langle f(B)\\,(f(A_B^{(i)}) - f(A)) \\rangle}{V}, \\qquad
        S_{Ti} = \\frac{\\langle (f(A) - f(A_B^{(i)}))^2 \\rangle}{2 V}

    with V the variance of f over A and B together. A row where an output is NaN (no level)
    is left out of the terms that use it. The intervals are ± 1.96 standard errors of the
    terms' means (the variance's own error neglected).

    Parameters
    ----------
    f_a, f_b : array, (samples,)
        The output over designs A and B.
    f_ab : array, (inputs, samples)
        The output over A with input i's column taken from B.

    Examples
    --------
    f = x₀ + 2 x₁ on uniform inputs: S = (1/5, 4/5), additive, so S_T = S.

    >>> a, b = unit_design(4096, 2, 0, "sobol")
    >>> f = lambda x: x[:, 0] + 2 * x[:, 1]
    >>> ab = np.stack([np.where(np.arange(2) == i, b, a) for i in range(2)])
    >>> s = sobol_indices(f(a), f(b), np.stack([f(x) for x in ab]))
    >>> s.first_order.round(2), s.total.round(2)
    (array([0.2, 0.8]), array([0.2, 0.8]))
    """
    both = np.concatenate([f_a, f_b])
    both = both[np.isfinite(both)]
    inputs = f_ab.shape[0]
    first = np.full(inputs, np.nan)
    total = np.full(inputs, np.nan)
    first_iv = np.full((inputs, 2), np.nan)
    total_iv = np.full((inputs, 2), np.nan)
    if both.size < 2:  # no output to vary (no level at all): no index
        return SobolIndices(first, total, first_iv, total_iv)
    v = float(np.var(both))
    if not v > 0:
        # A constant output: no input moves it.
        zero = np.zeros(inputs)
        return SobolIndices(zero, zero.copy(), np.zeros((inputs, 2)), np.zeros((inputs, 2)))
    for i in range(inputs):
        s_terms = f_b * (f_ab[i] - f_a) / v
        t_terms = (f_a - f_ab[i]) ** 2 / (2 * v)
        for terms, out, iv in ((s_terms, first, first_iv), (t_terms, total, total_iv)):
            kept = terms[np.isfinite(terms)]
            if kept.size < 2:
                continue
            mean = float(kept.mean())
            half = Z95 * float(kept.std(ddof=1)) / math.sqrt(kept.size)
            out[i] = mean
            iv[i] = (mean - half, mean + half)
    return SobolIndices(first, total, first_iv, total_iv)


def probability_interval(hits: int, samples: int) -> tuple[float, float]:
    """Wilson's 95 % score interval of a probability seen ``hits`` times in ``samples``.

    Examples
    --------
    >>> [round(x, 3) for x in probability_interval(50, 100)]
    [0.404, 0.596]
    """
    if samples == 0:
        return (0.0, 1.0)
    p = hits / samples
    z2 = Z95**2
    centre = (p + z2 / (2 * samples)) / (1 + z2 / samples)
    half = Z95 * math.sqrt(p * (1 - p) / samples + z2 / (4 * samples**2)) / (1 + z2 / samples)
    return (max(0.0, centre - half), min(1.0, centre + half))


@dataclass(frozen=True)
class Evaluations:
    """What the prediction says of every evaluated sample (one entry per sample)."""

    squeal: NDArray[np.bool_]
    spl: NDArray[np.float64]  #: NaN without a level
    frequency: NDArray[np.float64]
    regime: NDArray[np.int8]
    amplitude_status: NDArray[np.int8]
    warned: NDArray[np.bool_]  #: a scope warning of the analytical model applies
    computed: NDArray[np.bool_]  #: the model has an answer for it

    @staticmethod
    def concatenate(parts: Sequence[Evaluations]) -> Evaluations:
        return Evaluations(
            *(
                np.concatenate([getattr(p, f) for p in parts])
                for f in Evaluations.__dataclass_fields__
            )
        )

    def take(self, rows: slice) -> Evaluations:
        return Evaluations(*(getattr(self, f)[rows] for f in Evaluations.__dataclass_fields__))


#: Evaluations per call of the model: bounds a design's memory (the case arrays of one
#: chunk), whatever the samples.
CHUNK = 200_000


@dataclass(frozen=True)
class RiskDesign:
    """The samples of a risk analysis: each input's values over designs A and B."""

    a: Array  #: (samples, inputs) values
    b: Array

    @property
    def samples(self) -> int:
        return int(self.a.shape[0])

    def evaluated(self, sensitivity: bool) -> int:
        """Rows evaluated: A alone, or A, B and each A_B^(i)."""
        return self.samples * (self.a.shape[1] + 2 if sensitivity else 1)

    def between(self, start: int, stop: int) -> Array:
        """Rows ``start`` to ``stop`` of the evaluated rows (A, then B, then each A_B^(i):
        A with input i's column from B), made only when asked for."""
        n = self.samples
        parts = []
        at = start
        while at < stop:
            block, first = divmod(at, n)
            last = min(n, first + stop - at)
            if block == 0:
                parts.append(self.a[first:last])
            elif block == 1:
                parts.append(self.b[first:last])
            else:
                part = self.a[first:last].copy()
                part[:, block - 2] = self.b[first:last, block - 2]
                parts.append(part)
            at += last - first
        return np.concatenate(parts) if len(parts) != 1 else parts[0]

    def rows(self, sensitivity: bool) -> Array:
        """Every evaluated row of inputs (:meth:`between` all of them)."""
        return self.between(0, self.evaluated(sensitivity))


def design(
    distributions: Sequence[Distribution], samples: int, seed: int, method: Method
) -> RiskDesign:
    """The input values of ``samples`` draws of each distribution (designs A and B)."""
    return design_of(distributions, *unit_design(samples, len(distributions), seed, method))


def design_of(distributions: Sequence[Distribution], ua: Array, ub: Array) -> RiskDesign:
    """The input values of unit designs A and B (shared by the cases of a batch: common
    samples, which make their risks comparable)."""
    a = np.column_stack([d.quantile(ua[:, k]) for k, d in enumerate(distributions)])
    b = np.column_stack([d.quantile(ub[:, k]) for k, d in enumerate(distributions)])
    return RiskDesign(a, b)


@dataclass(frozen=True)
class SquealRisk:
    """The summary of a risk analysis; see docs/MODEL.md §11."""

    samples: int
    probability: float
    probability_interval: tuple[float, float]
    spl: Mapping[str, float] | None  #: p5, p50, p95 over squealing samples with a level [dB]
    frequency: Mapping[str, float] | None  #: p5, p50, p95 over squealing samples [Hz]
    regimes: Mapping[int, float]  #: fraction of samples in each Regime code
    amplitude_status: Mapping[int, float]  #: fraction in each AmplitudeStatus code
    out_of_scope: float  #: fraction of samples with a scope warning
    uncomputed: float  #: fraction of samples the model has no answer for
    squeal_indices: SobolIndices | None
    spl_indices: SobolIndices | None


def _percentiles(values: Array) -> dict[str, float] | None:
    kept = values[np.isfinite(values)]
    if kept.size == 0:
        return None
    p5, p50, p95 = np.percentile(kept, [5, 50, 95])
    return {"p5": float(p5), "p50": float(p50), "p95": float(p95)}


def _fractions(codes: NDArray[np.int8]) -> dict[int, float]:
    values, counts = np.unique(codes, return_counts=True)
    return {int(v): float(c) / codes.size for v, c in zip(values, counts, strict=True)}


def summarise(found: Evaluations, samples: int, sensitivity: bool) -> SquealRisk:
    """The risk of the evaluations of a design (A first; with ``sensitivity``, then B and
    each A_B^(i)). Samples the model has no answer for are left out of the probability and
    of every other figure, and counted apart."""
    a = found.take(slice(0, samples))
    ok = a.computed
    n = int(ok.sum())
    hits = int((a.squeal & ok).sum())
    squealing = a.squeal & ok
    squeal_ix = spl_ix = None
    if sensitivity:
        d = (found.squeal.size // samples) - 2
        f = np.where(found.computed, found.squeal.astype(float), np.nan)
        level = np.where(found.computed & found.squeal, found.spl, np.nan)
        blocks = [slice(k * samples, (k + 1) * samples) for k in range(d + 2)]
        squeal_ix = sobol_indices(f[blocks[0]], f[blocks[1]], np.stack([f[b] for b in blocks[2:]]))
        spl_ix = sobol_indices(
            level[blocks[0]], level[blocks[1]], np.stack([level[b] for b in blocks[2:]])
        )
    return SquealRisk(
        samples=samples,
        probability=hits / n if n else math.nan,
        probability_interval=probability_interval(hits, n),
        spl=_percentiles(a.spl[squealing]),
        frequency=_percentiles(a.frequency[squealing]),
        regimes=_fractions(a.regime[ok]),
        amplitude_status=_fractions(a.amplitude_status[ok]),
        out_of_scope=float((a.warned & ok).sum()) / max(n, 1),
        uncomputed=1.0 - n / samples,
        squeal_indices=squeal_ix,
        spl_indices=spl_ix,
    )


@dataclass(frozen=True)
class Input:
    """One uncertain input: a field of :class:`domain.batch.CaseBatch` (or one of
    :data:`CURVING_INPUTS`), its distribution, and whether its values are factors of the
    case's own (``relative``); a :class:`domain.variation.Varied`."""

    field: str
    distribution: Distribution
    relative: bool = False


@dataclass(frozen=True)
class UncertainCase(VariedCase):
    """A case whose ``inputs`` (:class:`Input`) vary, sampled from their distributions:
    a :class:`domain.variation.VariedCase` whose rows of input values are the samples."""

    inputs: Sequence[Input]


def evaluate_cases(
    cases: Sequence[UncertainCase],
    rows: Callable[[int, int, int], Array],
    sizes: Sequence[int],
    chunk: int = CHUNK,
    workers: int | None = None,
) -> Iterator[tuple[int, Evaluations]]:
    """Every case over its rows of input values (``rows(c, start, count)``: rows ``start``
    on of case c, made when needed; ``sizes[c]`` of them), as one batch of cases × samples ×
    wheel modes cut into calls of about ``chunk`` evaluations; each case's evaluations as
    soon as they are complete, in order. A sample squeals where any of its case's wheel
    modes does, with the level and frequency of the dominant one
    (:func:`domain.wheel_modes.dominant_modes`: the largest growth rate); it has no answer
    where a mode has none (as /predict refuses such a case). Memory holds one chunk's rows
    and one case's evaluations at a time."""
    from domain.batch import CaseBatch
    from domain.prediction import OUT_OF_SCOPE, predict

    scope = int(OUT_OF_SCOPE)
    # The work in pieces of at most ``chunk`` samples × modes, each within one case.
    pieces: list[tuple[int, int, int]] = []  # (case, first row, rows)
    for c, (case, size) in enumerate(zip(cases, sizes, strict=True)):
        step = max(1, chunk // case.modes)
        pieces += [(c, k, min(step, size - k)) for k in range(0, size, step)]
    done: list[Evaluations] = []  # the current case's
    at = 0
    while at < len(pieces):
        group: list[tuple[int, int, int]] = []
        size = 0
        while at < len(pieces) and (
            not group or size + pieces[at][2] * cases[pieces[at][0]].modes <= chunk
        ):
            group.append(pieces[at])
            size += pieces[at][2] * cases[pieces[at][0]].modes
            at += 1
        parts = [cases[c].fields(rows(c, k, n)) for c, k, n in group]
        names = parts[0].keys()
        p = predict(
            CaseBatch.from_arrays(**{f: np.concatenate([q[f] for q in parts]) for f in names}),
            workers=workers,
        )
        counts = np.concatenate([np.full(n, cases[c].modes) for c, _, n in group])
        dominant = dominant_modes(p.growth_rate, counts)
        every = np.minimum.reduceat(p.computed(), mode_starts(counts)).astype(bool)
        warned = (p.warnings.astype(np.int64) & scope) != 0
        first = 0
        for c, k, n in group:
            picked = dominant[first : first + n]
            done.append(
                Evaluations(
                    squeal=p.squeal[picked],
                    spl=p.spl[picked],
                    frequency=p.frequency[picked],
                    regime=p.regime[picked],
                    amplitude_status=p.amplitude_status[picked],
                    warned=warned[picked],
                    computed=every[first : first + n],
                )
            )
            first += n
            if k + n == sizes[c]:  # the case's last piece
                yield c, Evaluations.concatenate(done)
                done = []
