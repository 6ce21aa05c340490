"""What a task kind declares, and the helpers its analysis shares with the other kinds.

A kind is one object that answers every question the site asks about a kind of task, so that
models, services, views and templates never branch on a kind's name:

- the participant side: ``prompt``, ``choices`` (with their keys), ``slots``, default
  ``instructions``, whether the screen order is ``counterbalanced``, answer validation and the
  mapping of an on-screen answer to the canonical, analysed one;
- the study side: how a spec's attention items are checked (``trap_expected``);
- the analysis: ``analyse`` (a ``ResponseTable`` in, the JSON-ready result out), ``csv_rows``, the
  results page's section (``results_template``, ``results_context``) and ``figures``;
- simulated raters for dry runs and the demo crowd (``simulated_answer``, ``default_behaviour``);
- the power calculation (``power_inputs``, ``power``).

A new kind subclasses ``TaskKind`` in one module and names that module in the
``EVALSITE_TASK_KINDS`` setting (docs/architecture.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from evalsite.core.errors import BadRequest, Conflict


@dataclass(frozen=True)
class Choice:
    value: str
    label: str
    key: str

    def as_json(self) -> dict:
        return {"value": self.value, "label": self.label, "key": self.key}


@dataclass(frozen=True)
class PowerInput:
    """One number the design page asks for the kind's power calculation."""

    name: str
    label: str
    default: str


@dataclass(frozen=True)
class BehaviourParameter:
    """One parameter of the dry run's simulated raters: a number from ``low`` to ``high``, or with
    ``keyed`` an object of such numbers by name (a system's strength, a condition's rate); with
    ``keyed="either"``, one number or such an object."""

    low: float
    high: float
    keyed: str = "no"  # "no", "yes" or "either"

    def problem(self, name: str, value) -> str | None:
        """Why ``value`` will not do for the parameter ``name``; None when it will."""
        if isinstance(value, dict) and self.keyed in ("yes", "either"):
            if len(value) > 200:
                return f"{name!r} has {len(value)} entries; at most 200"
            for key, number in value.items():
                if not _in_range(number, self.low, self.high):
                    return f"{name}[{key!r}] must be a number from {self.low:g} to {self.high:g}, not {number!r}"
            return None
        if self.keyed == "yes":
            return f"{name!r} must be an object of numbers by name, not {value!r}"
        if not _in_range(value, self.low, self.high):
            return f"{name!r} must be a number from {self.low:g} to {self.high:g}, not {value!r}"
        return None


def _in_range(value, low: float, high: float) -> bool:
    # bool is an int in Python; NaN fails every comparison.
    return isinstance(value, (int, float)) and not isinstance(value, bool) and low <= value <= high


# Every kind's raters may answer at random, a share of them.
CARELESS = BehaviourParameter(0, 1)


# Every kind's power calculation takes these two after its own inputs.
ALPHA = PowerInput("alpha", "alpha", "0.05")
POWER = PowerInput("power", "power", "0.8")


class TaskKind:
    """Base class. Subclasses set ``name``, ``label``, ``slots``, ``choices``, ``prompt`` and
    ``instructions`` and implement ``analyse``, ``csv_rows`` and ``simulated_answer``."""

    name: str = ""
    # How the admin and the pages name the kind (the model field's choice label).
    label: str = ""
    slots: tuple[str, ...] = ("main",)
    choices: tuple[Choice, ...] = ()
    prompt: str = ""
    # The instructions a study of this kind gets when its spec gives none.
    instructions: str = ""
    # The canonical answers, as analysed; by default the on-screen values themselves.
    canonical_answers: tuple[str, ...] = ()
    # Whether the screen order of an item's stimuli is counterbalanced across raters.
    counterbalanced: bool = False
    # Whether the results page offers a choice of interval method (Wilson or Clopper-Pearson).
    offers_ci_choice: bool = False
    # The analysis' own options: name -> the values it takes, the first the default (the results
    # pages and exports take them as query parameters, e.g. ``?ties=split``).
    analysis_options: dict[str, tuple[str, ...]] = {}
    # The design page's inputs; ``power`` gets their values as floats.
    power_inputs: tuple[PowerInput, ...] = ()
    # The dry run's starting behaviour (the design page shows it as JSON), and the parameters it
    # may set (``behaviour_problems`` checks a behaviour against them).
    default_behaviour: dict = {}
    behaviour_parameters: dict[str, BehaviourParameter] = {}
    # The results page's section for this kind: a template's name, rendered with the page's context
    # (``result``, ``kind_result``, ``study``, ``kind`` and ``results_context``'s entries).
    results_template: str = ""

    # ---- participant side

    @property
    def paired(self) -> bool:
        """Whether an item shows two stimuli (a first and a second)."""
        return len(self.slots) == 2

    def choice_values(self) -> list[str]:
        return [choice.value for choice in self.choices]

    def validate(self, answer) -> str:
        """Return ``answer`` when it is one of the choices; raise otherwise, naming it: ``Conflict``
        (409) for an answer of another kind (the request schema allows every kind's), so that a
        schema-valid answer is refused as a mismatch with the item shown, ``BadRequest`` for
        anything else."""
        if not isinstance(answer, str) or answer not in self.choice_values():
            error = Conflict if isinstance(answer, str) else BadRequest
            raise error(f"answer {answer!r} is not one of {', '.join(self.choice_values())}", code="invalid_answer")
        return answer

    def canonical(self, answer: str, *, swapped: bool) -> str:
        """The analysed answer for an on-screen ``answer`` (``swapped``: the item's order on screen)."""
        return answer

    def on_screen(self, canonical: str, *, swapped: bool) -> str:
        """The on-screen answer that ``canonical`` maps to: the inverse of ``canonical``."""
        return canonical

    def slot_stimuli(self, item, *, swapped: bool) -> list[tuple[str, object]]:
        """(slot, stimulus) pairs in screen order."""
        return [("main", item.first)]

    def all_canonical_answers(self) -> list[str]:
        return list(self.canonical_answers or self.choice_values())

    def practice_feedback(self, item) -> str:
        """What the participant is told after answering the practice item ``item``: by default
        that there is no right answer, only their impression (a kind with one says it)."""
        return (
            "That was the practice item. There is no right or wrong answer: give your own impression. "
            "The real items start now."
        )

    # ---- study side

    def item_problems(self, *, role: str, first, second, emotion: str, expected) -> dict[str, str]:
        """What would make an item of this kind unservable or its check unpassable, by field.

        The one set of item rules: a spec's items (spec.py) and the admin's (``Item.clean``) are
        both checked here. ``first`` and ``second`` are Stimulus rows or None.
        """
        out: dict[str, str] = {}
        if first is None:
            out["first"] = "choose the stimulus to show"
        if self.paired and second is None:
            out["second"] = f"a {self.name} item shows two stimuli: choose the second"
        elif self.paired and first is not None and second.pk == first.pk:
            out["second"] = "this is the first stimulus again: choose another one to compare it with"
        elif not self.paired and second is not None:
            out["second"] = f"a {self.name} item shows one stimulus: leave the second empty"
        valid = self.all_canonical_answers()
        if role in ("gold", "trap"):
            if not (isinstance(expected, list) and expected and all(e in valid for e in expected)):
                out["expected"] = f"an attention check needs the answers that pass, among {', '.join(valid)}"
        elif expected:
            out["expected"] = "only attention checks (gold and trap items) have expected answers: leave it empty"
        if role == "trap" and first is not None and first.role != "trap":
            out["first"] = "a trapping item shows a trapping card: choose a stimulus of role 'trap'"
        return out

    # What a trapping card asks a participant of this kind to answer (blank: the first canonical answer).
    trap_card_answer: str = ""

    def card_answer(self) -> str:
        """The answer the admin's item generation asks of a trapping card for this kind."""
        return self.trap_card_answer or self.all_canonical_answers()[0]

    def trap_expected(self, card_answer: str) -> list[str] | None:
        """The canonical answers that pass a trapping item whose card asks for ``card_answer``;
        None when the card asks for something this kind cannot answer."""
        return [card_answer] if card_answer in self.all_canonical_answers() else None

    # ---- analysis

    def analyse(
        self, table, *, rng: np.random.Generator, ci_method: str = "wilson", n_boot: int = 200, options=None
    ) -> dict:
        """The JSON-ready analysis of ``table`` (a ``ResponseTable`` of this kind's study);
        ``options``: values of ``analysis_options`` (the defaults where missing)."""
        raise NotImplementedError

    def option_values(self, given: dict | None) -> dict[str, str]:
        """Every analysis option, given or default; ValueError naming an unknown value."""
        given = given or {}
        values = {}
        for name, allowed in self.analysis_options.items():
            value = given.get(name, allowed[0])
            if value not in allowed:
                raise ValueError(f"{name}={value!r} must be one of {', '.join(allowed)}")
            values[name] = value
        return values

    # results.csv's columns, in order: the header is written even when there are no rows (a kind
    # without them gets its first row's keys, and no header when it has none).
    csv_columns: tuple[str, ...] = ()

    def csv_rows(self, result: dict) -> list[dict]:
        """``result`` (of ``analyse``) as the rows of results.csv, each with ``csv_columns``."""
        raise NotImplementedError

    def results_context(self, result: dict) -> dict:
        """Extra context for ``results_template``: data laid out for the page."""
        return {}

    @property
    def results_page_template(self):
        """What the results page includes: ``results_template``'s name, or (overridden) a compiled
        ``django.template.Template``, for a kind that keeps its section in its own module."""
        return self.results_template

    def figures(self, result: dict) -> dict:
        """Figure name -> a function of no arguments that draws it (a matplotlib figure)."""
        return {}

    # ---- sequential stopping: the analysis' ``sequential`` part holds anytime-valid intervals

    # The stopping rules a study of this kind may declare: "decided" (every comparison the kind
    # makes is decided by its confidence sequence) and "precision" (every interval is narrow).
    stopping_rules: tuple[str, ...] = ()

    def stopping_reason(self, result: dict, rule: str, precision: float | None) -> str | None:
        """Why a study with this result may stop under ``rule``, or None while it may not."""
        return None

    def settled_items(self, result: dict, items) -> list[int]:
        """Of ``items`` (the study's rated items), those whose question is already answered:
        adaptive assignment sends new raters elsewhere. None settled unless a kind says so."""
        return []

    # ---- simulated raters

    def simulate(self, behaviour: dict, item, *, swapped: bool, careless: bool, rng: np.random.Generator) -> str:
        """What a simulated rater of ``behaviour`` answers on screen for ``item`` (shown ``swapped``):
        attention checks passed unless ``careless``, which answers at random."""
        if careless:
            return str(rng.choice(self.choice_values()))
        if item.expected:  # attention checks: an attentive rater passes them
            return self.on_screen(item.expected[0], swapped=swapped)
        return self.simulated_answer(behaviour, item, swapped=swapped, rng=rng)

    def simulated_answer(self, behaviour: dict, item, *, swapped: bool, rng: np.random.Generator) -> str:
        """What an attentive simulated rater of ``behaviour`` answers on screen for a rated ``item``."""
        raise NotImplementedError

    def behaviour_problems(self, behaviour) -> list[str]:
        """What is wrong with a dry run's ``behaviour``: unknown parameters, values of the wrong
        shape or out of range (each would otherwise fail inside the simulation)."""
        if not isinstance(behaviour, dict):
            return ["the behaviour must be a JSON object"]
        parameters = {**self.behaviour_parameters, "careless": CARELESS}
        known = ", ".join(parameters)
        problems = [f"unknown parameter {name!r} (known: {known})" for name in behaviour if name not in parameters]
        for name, value in behaviour.items():
            if name in parameters and (problem := parameters[name].problem(name, value)):
                problems.append(problem)
        return problems

    # ---- power

    def power(self, values: dict[str, float]) -> tuple[dict, str]:
        """The power calculation for the design page's ``values``: (result, a note on the method)."""
        raise NotImplementedError


def rounded(x, digits: int = 4):
    """A number (or nested list of them) rounded for JSON; NaN and None become None."""
    if x is None:
        return None
    if isinstance(x, np.ndarray) and x.ndim == 0:
        x = x.item()
    if isinstance(x, list | tuple | np.ndarray):
        return [rounded(v, digits) for v in x]
    x = float(x)
    return None if np.isnan(x) else round(x, digits)


def p_value(x):
    """A p-value to four significant digits (fixed decimals would print 3e-9 as 0.0)."""
    return None if x is None else float(f"{float(x):.4g}")


def percent(counts: np.ndarray) -> list[float]:
    total = counts.sum()
    return [rounded(100 * c / total, 2) if total else None for c in counts]
