"""From the domain's result arrays to response records (plain dicts, JSON- and CSV-ready)."""

from __future__ import annotations

import csv
import io
import math
from typing import Any

import msgspec
import numpy as np

from domain.coupling import (
    CouplingEffect,
    Regime,
    coupling_effect,
    max_stiffness_coupling_damping,
)
from domain.coupling import optimum_mode_angles as optimum_angles
from domain.prediction import (
    SCOPE_WARNING_TEXT,
    AmplitudeStatus,
    Linearisation,
    ScopeWarning,
    SquealPrediction,
)
from service.fastpath import struct_for
from service.schemas import CreepState, Prediction, Scope, ScopeIssue

REGIME_NAMES = {
    Regime.UNCOUPLED: "uncoupled",
    Regime.VISCOUS_COUPLING: "viscous_coupling",
    Regime.STIFFNESS_COUPLING: "stiffness_coupling",
}
EFFECT_NAMES = {
    CouplingEffect.NONE: "none",
    CouplingEffect.AMPLIFYING: "amplifying",
    CouplingEffect.DECAYING: "decaying",
}
STATUS_NAMES = {
    AmplitudeStatus.SOLVED: "solved",
    AmplitudeStatus.NO_SQUEAL: "no_squeal",
    AmplitudeStatus.SLIP_REGION: "slip_region",
    AmplitudeStatus.UNBOUNDED: "unbounded",
}
WARNING_CODES = {
    ScopeWarning.REVERSE_SLIDING: "reverse_sliding",
    ScopeWarning.HIGH_SPL: "high_spl",
    ScopeWarning.NON_PROPORTIONAL_DAMPING: "non_proportional_damping",
    ScopeWarning.SLIP_REGION: "slip_region",
    ScopeWarning.UNBOUNDED: "unbounded",
    ScopeWarning.STIFFNESS_COUPLING: "stiffness_coupling",
}


def _nullable(a: np.ndarray[Any, Any]) -> list[float | None]:
    return [v if math.isfinite(v) else None for v in a.tolist()]


def _names(codes: np.ndarray[Any, Any], table: dict[Any, str]) -> list[str]:
    lookup = {int(k): v for k, v in table.items()}
    return [lookup[c] for c in codes.tolist()]


_PredictionStruct = struct_for(Prediction)
_Creep = struct_for(CreepState)
_Scope = struct_for(Scope)
_Issue = struct_for(ScopeIssue)
_WARNING_LISTS: dict[int, list[Any]] = {}


def _warnings(flags: int) -> list[Any]:
    # The flag words recur across a batch: build each list once and share it.
    found = _WARNING_LISTS.get(flags)
    if found is None:
        found = [
            _Issue(code=WARNING_CODES[w], message=SCOPE_WARNING_TEXT[w])
            for w in WARNING_CODES
            if flags & w
        ]
        _WARNING_LISTS[flags] = found
    return found


def prediction_records(p: SquealPrediction) -> list[Any]:
    """One /predict record per case, in batch order, as structs that encode to the
    :class:`service.schemas.Prediction` JSON (field for field)."""
    lin = p.linearisation
    columns = zip(
        p.squeal.tolist(),
        _nullable(p.spl),
        _nullable(p.velocity_amplitude),
        _nullable(p.velocity_amplitude_taylor),
        p.frequency.tolist(),
        p.growth_rate.tolist(),
        p.mode.tolist(),
        _names(p.regime, REGIME_NAMES),
        _names(p.coupling_effect, EFFECT_NAMES),
        p.modal_damping.tolist(),
        lin.friction.tolist(),
        lin.nominal_creepage.tolist(),
        lin.slip_slope.tolist(),
        lin.sliding_slope.tolist(),
        p.within_creep_model.tolist(),
        _names(p.amplitude_status, STATUS_NAMES),
        _nullable(p.non_proportionality),
        p.reverse_sliding_limit.tolist(),
        p.warnings.tolist(),
        strict=True,
    )
    P, C, S = _PredictionStruct, _Creep, _Scope
    return [
        P(
            squeal=sq,
            spl=spl,
            velocity_amplitude=A,
            velocity_amplitude_taylor=At,
            frequency=fr,
            growth_rate=gr,
            mode=mo,
            regime=rg,
            coupling_effect=ce,
            modal_damping=md,
            creep=C(friction=mu, nominal_creepage=xo, slip_slope=k1, sliding_slope=k2),
            scope=S(
                within_creep_model=wi,
                amplitude_status=st,
                non_proportionality=fnp,
                reverse_sliding_limit=lim,
                warnings=_warnings(w),
            ),
        )
        for (sq, spl, A, At, fr, gr, mo, rg, ce, md, mu, xo, k1, k2, wi, st, fnp, lim, w) in columns
    ]


def encode(content: Any) -> bytes:
    """JSON bytes of records (structs) and plain containers."""
    return _ENCODER.encode(content)


_ENCODER = msgspec.json.Encoder()


CSV_COLUMNS = (
    "squeal",
    "spl",
    "velocity_amplitude",
    "velocity_amplitude_taylor",
    "frequency",
    "growth_rate",
    "mode",
    "regime",
    "coupling_effect",
    "modal_damping",
    "creep.friction",
    "creep.nominal_creepage",
    "creep.slip_slope",
    "creep.sliding_slope",
    "scope.within_creep_model",
    "scope.amplitude_status",
    "scope.non_proportionality",
    "scope.reverse_sliding_limit",
    "scope.warnings",
)


def _cell(v: Any) -> Any:
    return ("true" if v else "false") if isinstance(v, bool) else ("" if v is None else v)


def records_csv(records: list[Any]) -> bytes:
    """Flatten records to CSV with dotted columns; warnings as ';'-joined codes."""
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(CSV_COLUMNS)
    for r in records:
        c, s = r.creep, r.scope
        writer.writerow(
            [
                _cell(v)
                for v in (
                    r.squeal,
                    r.spl,
                    r.velocity_amplitude,
                    r.velocity_amplitude_taylor,
                    r.frequency,
                    r.growth_rate,
                    r.mode,
                    r.regime,
                    r.coupling_effect,
                    r.modal_damping,
                    c.friction,
                    c.nominal_creepage,
                    c.slip_slope,
                    c.sliding_slope,
                    s.within_creep_model,
                    s.amplitude_status,
                    s.non_proportionality,
                    s.reverse_sliding_limit,
                    ";".join(w.code for w in s.warnings),
                )
            ]
        )
    return out.getvalue().encode()


def stability_record(lin: Linearisation, non_proportionality: float) -> dict[str, Any]:
    """The /stability answer of a one-case linearisation."""
    m = lin.modes
    c = lin.case
    exact = lin.exact()
    stiff = int(m.regime[0]) == Regime.STIFFNESS_COUPLING
    pairs = lin.growth_rate_pairs()
    opt = optimum_angles(lin.friction, c.sliding_direction)
    ww, wr = np.sqrt(m.wheel_frequency_squared), np.sqrt(m.rail_frequency_squared)
    c_max = max_stiffness_coupling_damping(
        c.wheel_mass, lin.rail_mass, c.contact_stiffness, lin.friction, ww, wr
    )
    modes = [
        {
            "index": i + 1,
            "frequency": float(m.frequency[0, i]),
            "modal_mass": float(m.modal_mass[0, i].real),
            "modal_damping": float(m.system_modal_damping[0, i]),
            "modal_damping_pair": m.system_modal_damping_pair[0, i].tolist() if stiff else None,
            "forcing_factor": float(m.forcing_factor[0, i].real),
            "effective_damping": float(lin.effective_damping[0, i]),
            "growth_rate": float(lin.growth_rates[0, i]),
            "growth_rate_pair": pairs[0, i].tolist() if stiff else None,
        }
        for i in range(2)
    ]

    def opt_value(x: np.ndarray[Any, Any]) -> float | None:
        v = float(x[0])
        return v if math.isfinite(v) else None

    return {
        "regime": REGIME_NAMES[Regime(int(m.regime[0]))],
        "coupling_effect": EFFECT_NAMES[CouplingEffect(int(coupling_effect(m.coupling_factor)[0]))],
        "discriminant": float(m.discriminant[0]),
        "coupling_factor": float(m.coupling_factor[0]),
        "friction": float(lin.friction[0]),
        "uncoupled_frequencies": {
            "wheel": float(ww[0] / (2 * np.pi)),
            "rail": float(wr[0] / (2 * np.pi)),
        },
        "modes": modes,
        "exact": {
            "growth_rates": exact.growth_rates[0].tolist(),
            "frequencies": exact.frequencies[0].tolist(),
        },
        "non_proportionality": non_proportionality if math.isfinite(non_proportionality) else None,
        "optimum": {
            "mode_angle": opt_value(opt.amplification_angle),
            "coupling_factor": opt_value(opt.amplification_factor),
            "decay_mode_angle": float(opt.decay_angle[0]),
            "decay_coupling_factor": float(opt.decay_factor[0]),
            "max_stiffness_coupling_damping": float(c_max[0]),
        },
    }
