"""manage.py demo_crowd — fill the demo studies with simulated participants over HTTP.

The participants use the running site's participant API like the pages do, in real time (each
waits for its clips to play, as the server insists), many at once. Their answers follow stated
behaviour per system (looked up in the database: the API itself never names a system), so that the
results pages show an analysis at once.
"""

from __future__ import annotations

import json
import math
import time
import urllib.error
import urllib.request
from concurrent.futures import ThreadPoolExecutor

import numpy as np
from django.core.management.base import BaseCommand, CommandError
from tqdm import tqdm

from evalsite.participation.models import Assignment
from evalsite.studies.models import Item, Study
from evalsite.tasks import kind_of

# The demo crowd's raters for studies of each kind, as in the paper's findings; a study of another
# kind gets its kind's default behaviour.
BEHAVIOUR = {
    "preference": {
        "strengths": {"base": 0.0, "decomp": 0.15, "regions": 0.5, "full": 0.7, "original": 2.0},
        "ties": 0.4,
    },
    "realism": {"means": {"base": 2.6, "decomp": 2.9, "regions": 3.3, "full": 3.6, "original": 4.4}, "sd": 0.9},
    "emotion": {"recognition": {"av": 0.77, "video": 0.52, "audio": 0.68}},
}


def _call(base: str, method: str, path: str, body: dict | None = None) -> tuple[int, dict]:
    data = None if body is None else json.dumps(body).encode()
    request = urllib.request.Request(  # noqa: S310 (http(s) only: checked in handle)
        base + path, data=data, method=method, headers={"Content-Type": "application/json"}
    )
    try:
        with urllib.request.urlopen(request, timeout=30) as answer:  # noqa: S310 (the demo's own server)
            return answer.status, json.loads(answer.read() or b"{}")
    except urllib.error.HTTPError as error:
        return error.code, json.loads(error.read() or b"{}")


def play(base: str, study: Study, number: int, careless: float, progress) -> str:
    rng = np.random.default_rng(number)
    pid = f"crowd-{number}"
    status, body = _call(
        base,
        "POST",
        f"/api/v1/studies/{study.slug}/sessions",
        {"participant_id": pid, "consent": True, "browser_key": pid},
    )
    if status not in (200, 201):
        return body.get("error", str(status))
    token = body["session"]
    is_careless = rng.random() < careless
    while True:
        status, body = _call(base, "GET", f"/api/v1/sessions/{token}/next")
        if status != 200:
            return body.get("error", str(status))
        if body["item"] is None:
            break
        shown = body["item"]
        item = Item.objects.select_related("first__system", "second__system").get(pk=shown["id"])
        swapped = Assignment.objects.get(session__token=token, item=item).swapped
        kind = kind_of(study)
        behaviour = BEHAVIOUR.get(kind.name, kind.default_behaviour)
        answer = kind.simulate(behaviour, item, swapped=swapped, careless=is_careless, rng=rng)
        durations = {s["slot"]: s["duration"] for s in shown["stimuli"]}
        time.sleep(max(durations.values()) + 0.05)  # the server refuses answers sooner than the clip
        _call(
            base,
            "POST",
            f"/api/v1/sessions/{token}/responses",
            {"item": item.pk, "answer": answer, "response_ms": 2500, "played": durations},
        )
        progress.update(1)
    status, body = _call(base, "POST", f"/api/v1/sessions/{token}/complete", {})
    return body.get("completion_code", body.get("error", str(status)))


class Command(BaseCommand):
    help = "Fill the demo studies with simulated participants through the running site's API."

    def add_arguments(self, parser):
        parser.add_argument("--base-url", default="http://127.0.0.1:8000")
        parser.add_argument("--studies", nargs="*", default=["aam-preference", "realism", "emotion-recognition"])
        parser.add_argument("--careless", type=float, default=0.05, help="Share of participants who answer at random.")
        parser.add_argument("--threads", type=int, default=96)

    def handle(self, *args, base_url, studies, careless, threads, **options):
        base = base_url.rstrip("/")
        if not base.startswith(("http://", "https://")):
            raise CommandError(f"--base-url {base_url!r} must be an http:// or https:// URL", returncode=2)
        try:
            _call(base, "GET", "/healthz")
        except OSError as error:
            raise CommandError(f"no site at {base} ({error}): start it with make demo first", returncode=2) from None
        jobs = []
        for slug in studies:
            study = Study.objects.filter(slug=slug).first()
            if study is None:
                raise CommandError(f"no study {slug!r}: run make demo first", returncode=2)
            rated = study.items.filter(role=Item.Role.TEST)
            needed = sum(max(i.target_ratings - i.complete_ratings, 0) for i in rated)
            # Enough participants for every rating, plus the careless ones who will not count.
            n = math.ceil(needed / study.items_per_participant * (1 + 2 * careless))
            start = study.sessions.count()
            jobs += [(study, start + k) for k in range(n)]
        total = sum(s.items_per_participant + s.items.exclude(role=Item.Role.TEST).count() for s, _ in jobs)
        codes: dict[str, int] = {}
        with (
            tqdm(total=total, desc="simulated answers", unit="answer") as progress,
            ThreadPoolExecutor(threads) as pool,
        ):
            for code in pool.map(lambda job: play(base, job[0], job[1] + 1000 * job[0].pk, careless, progress), jobs):
                codes[code] = codes.get(code, 0) + 1
        self.stdout.write(
            f"{len(jobs)} simulated participants: " + ", ".join(f"{k}: {v}" for k, v in sorted(codes.items()))
        )
        for slug in studies:
            self.stdout.write(f"  results: {base}/studies/{slug}/results/")
