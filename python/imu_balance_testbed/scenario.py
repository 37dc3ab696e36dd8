"""Scenarios and their runs, comparisons and push-limit searches."""

from __future__ import annotations

import json
import pathlib
import threading
from dataclasses import dataclass, field
from typing import Any, Mapping, Optional, Sequence

import pandas as pd

from . import _calls, _native
from .errors import Interrupted, UsageError

__all__ = ["Scenario", "Run"]


def _frame(columns):
    """A DataFrame over the engine's arrays, in their order, not copied."""
    return pd.DataFrame(dict(columns), copy=False)


class Scenario:
    """A scenario the testbed accepted: the TOML of ``scenarios/*.toml``,
    validated once by the same reader as ``testbed run``'s.

    Immutable; :meth:`with_overrides` returns a new one. Pickles as its text
    (a dask worker or a process pool reads it again).
    """

    __slots__ = ("_s",)

    def __init__(self, native: _native.Scenario):
        self._s = native

    # -- making one ---------------------------------------------------------

    @classmethod
    def load(cls, path: str | pathlib.Path) -> "Scenario":
        """Reads and validates the scenario file at ``path``; raises
        :class:`~imu_balance_testbed.ScenarioError` with its line and field."""
        return cls(_native.Scenario.load(pathlib.Path(path)))

    @classmethod
    def from_toml(cls, text: str, path: str | pathlib.Path | None = None) -> "Scenario":
        """Validates scenario text; ``path`` only names it in errors and
        results."""
        return cls(_native.Scenario.from_toml(text, None if path is None else pathlib.Path(path)))

    def with_overrides(self, overrides: Mapping[str, Any]) -> "Scenario":
        """A new scenario with each ``key: value`` set as if written in the
        file, e.g. ``{"controller.kp_per_s2": 12.0, "plant.base_mass_kg":
        40.0, "variants.rapier_kf.estimator.kind": "raw"}``. Keys name
        fields as the errors do (``variants[1].controller.law``, 0-based),
        or a variant by its name. A refused value raises ScenarioError
        naming the override and the allowed range."""
        return Scenario(self._s.with_overrides(dict(overrides)))

    def __reduce__(self):
        return (Scenario.from_toml, (self.toml, str(self.path)))

    def __repr__(self) -> str:
        return f"Scenario({self.name!r}, kind={self.kind!r}, variants={self.variants!r})"

    # -- what it is ---------------------------------------------------------

    @property
    def name(self) -> str:
        return self._s.name

    @property
    def description(self) -> Optional[str]:
        return self._s.description

    @property
    def path(self) -> pathlib.Path:
        return pathlib.Path(self._s.path)

    @property
    def kind(self) -> str:
        """``balance``, ``pendulum_rig``, ``imu_emulation`` or ``navigation``."""
        return self._s.kind

    @property
    def seed(self) -> int:
        return self._s.seed

    @property
    def trials(self) -> Optional[int]:
        """Trials per variant of a comparison; None for a rig or emulation."""
        return self._s.trials

    @property
    def duration_s(self) -> float:
        return self._s.duration_s

    @property
    def variants(self) -> list[str]:
        """The variants' names in the file's order (empty for a rig or an
        emulation)."""
        return self._s.variants

    @property
    def toml(self) -> str:
        """The text it was read from, with any overrides set."""
        return self._s.toml

    def check(self) -> str:
        """What ``testbed check`` prints: the experiment as resolved."""
        return self._s.describe()

    # -- running it ---------------------------------------------------------

    def run(
        self,
        variant: Optional[str] = None,
        trial: int = 0,
        seed: Optional[int] = None,
        *,
        controller_fmu: str | pathlib.Path | None = None,
        progress: bool = True,
    ) -> "Run":
        """One trial in memory (nothing written): of ``variant`` (which may
        be left out when the scenario has one; a balance or navigation
        scenario), of the rig schedule, or of the IMU emulation. ``trial`` draws that trial's random streams, as
        :meth:`compare`'s trial of that index does; ``seed`` replaces the
        scenario's."""
        fmu = None if controller_fmu is None else pathlib.Path(controller_fmu)
        summary, columns = _calls.call(
            lambda ticks: self._s.run(variant, trial, seed, fmu, ticks),
            total=self._s.steps(variant) or None,
            desc=f"{self.name} {variant or ''}".strip(),
            progress=progress,
        )
        return Run(self, variant, trial, seed, fmu, json.loads(summary), _frame(columns))

    def run_all(self, trial: int = 0, seed: Optional[int] = None, *, progress: bool = True) -> dict[str, "Run"]:
        """:meth:`run` of every variant, by name."""
        return {v: self.run(v, trial, seed, progress=progress) for v in self.variants}

    def trial(
        self,
        variant: Optional[str] = None,
        trial: int = 0,
        seed: Optional[int] = None,
        *,
        controller_fmu: str | pathlib.Path | None = None,
    ) -> dict:
        """One balance trial's figures as :meth:`compare` counts them
        (``rms_m``, ``fell``, ``fall_time_s``, ``mpc_fallbacks``,
        ``pitch_error_rms_deg``; struck, ``peak_error_m`` and
        ``recovery_time_s``; with an impact detector,
        ``detection_latency_s`` and ``false_triggers``; ``error``), without
        a recording."""
        fmu = None if controller_fmu is None else pathlib.Path(controller_fmu)
        if threading.current_thread() is not threading.main_thread():
            # A worker thread of a sweep: its main thread takes the Ctrl-C.
            return json.loads(self._s.trial(variant, trial, seed, fmu))
        # On the main thread (a user's call, a process pool's worker): on a
        # thread of its own, so that Ctrl-C stops it at once.
        text = _calls.call(lambda ticks: self._s.trial(variant, trial, seed, fmu), total=None, desc="", progress=False)
        return json.loads(text)

    def compare(
        self,
        trials: Optional[int] = None,
        jobs: Optional[int] = None,
        *,
        variants: Optional[Sequence[str]] = None,
        seed: Optional[int] = None,
        controller_fmu: str | pathlib.Path | None = None,
        out: str | pathlib.Path | None = None,
        overwrite: bool = False,
        progress: bool = True,
    ) -> pd.DataFrame:
        """``testbed compare --json``: one row per variant, the same numbers
        bit for bit; the report's other fields are in ``df.attrs``. A
        navigation comparison also writes its compare.json and plot under
        ``out`` (``runs/`` by default), as the CLI does.

        On Ctrl-C, raises :class:`~imu_balance_testbed.Interrupted` whose
        ``partial`` is a DataFrame of the trials that had finished."""
        fmu = None if controller_fmu is None else pathlib.Path(controller_fmu)
        names = None if variants is None else list(variants)
        n_variants = len(names) if names is not None else max(len(self.variants), 1)
        total = n_variants * (trials or self.trials or 1)
        try:
            text = _calls.call(
                lambda ticks: self._s.compare(
                    trials, names, seed, jobs, fmu, None if out is None else pathlib.Path(out), overwrite, ticks
                ),
                total=total,
                desc=f"compare {self.name}",
                progress=progress,
            )
        except Interrupted as e:
            e.partial = pd.DataFrame(e.done)
            raise
        report = json.loads(text)
        rows = report.pop("rows")
        df = pd.DataFrame(rows)
        df.attrs.update(report)
        return df

    def push_limit(
        self,
        variants: Optional[Sequence[str]] = None,
        trials: Optional[int] = None,
        *,
        seed: Optional[int] = None,
        jobs: Optional[int] = None,
        controller_fmu: str | pathlib.Path | None = None,
        progress: bool = True,
    ) -> pd.DataFrame:
        """``testbed push-limit --json``: the largest impulse (a strike: the
        object's momentum) each variant survives (bisection to 1 N·s), one
        row per variant with its ``law`` and, beside a scenario's oracles,
        ``ratio_to_oracle``; the report's other fields are in ``df.attrs``."""
        fmu = None if controller_fmu is None else pathlib.Path(controller_fmu)
        names = None if variants is None else list(variants)
        text = _calls.call(
            lambda ticks: self._s.push_limit(names, trials, seed, jobs, fmu, ticks),
            total=len(names) if names is not None else len(self.variants),
            desc=f"push-limit {self.name}",
            progress=progress,
        )
        report = json.loads(text)
        df = pd.DataFrame(report.pop("rows"))
        df.attrs.update(report)
        return df


@dataclass(frozen=True)
class Run:
    """One trial of a scenario, held in memory.

    ``timeseries`` has the columns of ``timeseries.csv`` (``imu.csv`` for an
    emulation), names with their units, an empty cell as NaN; ``summary``
    is the dict of ``summary.json`` without the files (none were written).
    """

    scenario: Scenario
    variant: Optional[str]
    trial: int
    seed: Optional[int]
    controller_fmu: Optional[pathlib.Path]
    summary: dict
    timeseries: pd.DataFrame = field(repr=False)

    @property
    def fell(self) -> Optional[bool]:
        """Whether the robot fell (None for a rig or an emulation)."""
        return self.summary.get("fell")

    @property
    def rms_m(self) -> Optional[float]:
        """RMS balance error over the scenario's window, m; None when the
        robot fell (or for a rig or an emulation)."""
        return self.summary.get("rms_m")

    def save(
        self, out: str | pathlib.Path = "runs", *, overwrite: bool = False, mcap: bool = False, csv: bool = True
    ) -> pathlib.Path:
        """Writes what ``testbed run --out OUT --variant V --trial N`` writes
        (timeseries.csv, summary.json, the plot) and returns the run's
        folder. The engine runs the trial again into the files: it is
        deterministic, so they hold this run's numbers. ``mcap=True`` also
        records ``run.mcap`` (``--record mcap``); ``csv=False`` leaves the
        CSV out (``--no-csv``)."""
        try:
            text = self.scenario._s.save(
                pathlib.Path(out), self.variant, self.trial, self.seed, overwrite, self.controller_fmu, None, mcap, csv
            )
        except UsageError as e:
            # The CLI's words for its flags, in this call's.
            raise UsageError(str(e).replace("pass --overwrite", "pass overwrite=True").replace(
                "or --out DIR", "or another out").replace("--no-csv", "csv=False").replace(
                "add --record mcap", "pass mcap=True")) from None
        report = json.loads(text)
        summary = report["runs"][0] if "runs" in report else report
        return pathlib.Path(summary["timeseries"] or summary["mcap"]).parent
