"""A fourth task kind, declared in this one file, as a project adding one would: a lip-sync
judgement (is the speech in sync with the lips?). The test beside it runs a study of it end to end."""

from __future__ import annotations

import numpy as np
from django.template import Template

from evalsite.stats import inference
from evalsite.stats import power as sample_size
from evalsite.tasks import plotting
from evalsite.tasks.base import ALPHA, BehaviourParameter, Choice, PowerInput, TaskKind, rounded

RESULTS = """<h2>Lip sync</h2>
<table class="lipsync"><thead><tr><th>system</th><th>in sync</th><th>95% CI</th><th>n</th></tr></thead>
<tbody>{% for name, row in kind_result.systems.items %}<tr><td>{{ name }}</td><td>{{ row.rate }}</td>
<td>[{{ row.ci.0 }}, {{ row.ci.1 }}]</td><td>{{ row.n }}</td></tr>{% endfor %}</tbody></table>
<p class="best">best in sync: {{ best_system }}</p>
"""


class LipSyncKind(TaskKind):
    name = "lipsync"
    label = "lip-sync judgement"
    choices = (Choice("sync", "In sync", "1"), Choice("off", "Out of sync", "2"))
    prompt = "Do the lips move in time with the speech?"
    instructions = "You will see a talking face. Say whether its lips move in time with its speech."
    power_inputs = (
        PowerInput("rate", "Expected share in sync", "0.8"),
        PowerInput("half_width", "half-width", "0.1"),
        ALPHA,
    )
    default_behaviour = {"in_sync": {}, "careless": 0.0}
    behaviour_parameters = {"in_sync": BehaviourParameter(0, 1, keyed="yes")}  # P(in sync) by system

    @property
    def results_page_template(self):
        return Template(RESULTS)

    def analyse(self, table, *, rng, ci_method="wilson", n_boot=200, options=None) -> dict:
        system = np.array(table.items.first_system)[table.item] if table.n else np.array([], str)
        in_sync = table.answer == self.all_canonical_answers().index("sync")
        systems = {}
        for name in sorted(set(system)):
            mine = system == name
            low, high = inference.proportion_ci(int(in_sync[mine].sum()), int(mine.sum()), method=ci_method)
            systems[name] = {
                "rate": rounded(in_sync[mine].mean()),
                "ci": [rounded(low), rounded(high)],
                "n": int(mine.sum()),
            }
        return {"systems": systems}

    def csv_rows(self, result: dict) -> list[dict]:
        return [{"system": name, "rate": s["rate"], "n": s["n"]} for name, s in result["systems"].items()]

    def results_context(self, result: dict) -> dict:
        rates = {name: s["rate"] for name, s in result["systems"].items()}
        return {"best_system": max(rates, key=rates.get) if rates else "-"}

    def figures(self, result: dict) -> dict:
        return {"lipsync": lambda: _figure(result)} if result["systems"] else {}

    def simulated_answer(self, behaviour, item, *, swapped, rng) -> str:
        rate = behaviour.get("in_sync", {}).get(item.first.system.slug, 0.5)
        return "sync" if rng.random() < rate else "off"

    def power(self, values):
        result = sample_size.recognition_ratings_needed(values["rate"], values["half_width"], alpha=values["alpha"])
        return {"ratings": result["ratings"]}, "Ratings per system for a Wilson interval no wider than that."


def _figure(result: dict):
    plt = plotting.pyplot()
    fig, ax = plt.subplots(figsize=(4, 3))
    names = list(result["systems"])
    ax.bar(range(len(names)), [result["systems"][n]["rate"] for n in names], color=plotting.BAR)
    ax.set_xticks(range(len(names)), names)
    return fig


KIND = LipSyncKind()
