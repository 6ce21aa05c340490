// The participant page: consent, instructions, the items, the completion code.
// Everything goes through the participant API (docs/participant-api.md); the server checks
// every answer again (must-watch, order, choices), so this page only has to be honest, not trusted.
"use strict";

(function () {
  const config = JSON.parse(document.getElementById("study-config").textContent);
  const api = "/api/v1";
  const $ = (id) => document.getElementById(id);
  const storageKey = (pid) => `vtts:${config.slug}:${pid}`;
  // This browser's key for the participant's session: the server resumes a session only for the
  // browser that started it (or for its resume code), so a participant id alone cannot take it over.
  function browserKey(pid) {
    const name = `${storageKey(pid)}:key`;
    let key = localStorage.getItem(name);
    if (!key) {
      const bytes = crypto.getRandomValues(new Uint8Array(32));
      key = btoa(String.fromCharCode(...bytes)).replace(/[+/=]/g, (c) => ({ "+": "-", "/": "_", "=": "" })[c]);
      localStorage.setItem(name, key);
    }
    return key;
  }
  // A phone or tablet without a keyboard: key hints would only take room.
  const touchOnly = window.matchMedia("(hover: none) and (pointer: coarse)").matches;
  if (touchOnly) document.documentElement.classList.add("touch");
  let participant = config.participant;
  let token = null;
  let current = null; // {item, shownAt, played: {slot: seconds}, ended: Set}
  let welcomeBack = false;
  const preloaded = new Map();

  function show(id) {
    for (const section of document.querySelectorAll("main > section")) section.hidden = section.id !== id;
    const heading = $(id) && $(id).querySelector("h2");
    if (heading) {
      heading.setAttribute("tabindex", "-1");
      heading.focus({ preventScroll: true });
    }
  }

  function status(text) {
    $("status").textContent = text || "";
  }

  // A problem stays on the page, with what to do about it, until the participant acts on it: a
  // later hint ("You can answer now.") must not replace it, or the participant clicks and
  // nothing seems to happen.
  function problem(message, actions) {
    $("problem-text").textContent = message;
    $("problem-actions").replaceChildren(
      ...actions.map(([label, act]) => {
        const button = document.createElement("button");
        button.type = "button";
        button.textContent = label;
        button.addEventListener("click", () => {
          clearProblem();
          act();
        });
        return button;
      }),
    );
    $("problem").hidden = false;
    status(""); // a hint beside the problem ("You can answer now.") would contradict it
    $("problem").scrollIntoView({ block: "nearest" });
  }

  function clearProblem() {
    $("problem").hidden = true;
    $("problem-text").textContent = "";
    $("problem-actions").replaceChildren();
  }

  const reload = () => window.location.reload();

  // What the participant can do about each refusal the API gives (docs/participant-api.md);
  // `retry` repeats the request that failed. Every entry offers a way forward.
  function explain(result, retry) {
    const data = result.data || {};
    const message = data.message || "Something went wrong.";
    const onward = ["Continue", () => next()];
    switch (data.error) {
      case "not_watched":
        return problem("Please play the clip to the end, without skipping, before you answer.", [
          ["Play again from the start", () => replayCurrent()],
        ]);
      case "answered_too_soon":
        return problem("That was quicker than the clip lasts. Please take a moment, then answer again.", [
          ["Answer again", () => unlockWhenWatched()],
        ]);
      case "already_answered":
      case "out_of_order":
      case "item_not_assigned":
        return problem("The study has moved on, perhaps in another tab or window: this item is already answered or no longer yours.", [onward]);
      case "reservation_expired":
        return problem("You were away for a while, so this item went to someone else. You can go on with the next one.", [onward]);
      case "session_finished":
        return problem("This session has already ended, perhaps in another tab or window.", [["Show my code", () => complete()]]);
      case "unknown_session":
        return problem("This page's session is not known to the study any more.", [["Start again", () => {
          localStorage.removeItem(storageKey(participant));
          reload();
        }]]);
      case "rate_limited":
        return problem("The study is busy. Please wait half a minute, then try again.", [["Try again", retry]]);
      case "offline":
        return problem(message, [["Try again", retry], ["Reload the page", reload]]);
      default:
        if (result.status >= 500 || result.status === 0 || data.error === "bad_response") {
          return problem("The study's server had a problem; your progress is kept.", [["Try again", retry], ["Reload the page", reload]]);
        }
        return problem(message, [["Try again", retry], ["Reload the page", reload]]);
    }
  }

  const sleep = (ms) => new Promise((resolve) => setTimeout(resolve, ms));

  // A lost connection or a 503 (the server or its database restarting) is retried with back-off:
  // every request is safe to repeat (a repeated answer is refused with 409 and the first stands).
  async function call(method, path, body) {
    for (let attempt = 0; ; attempt++) {
      let response = null;
      try {
        response = await fetch(api + path, {
          method,
          headers: body ? { "Content-Type": "application/json" } : {},
          body: body ? JSON.stringify(body) : undefined,
          credentials: "same-origin",
        });
      } catch (error) {
        response = null;
      }
      if ((response === null || response.status === 503) && attempt < 6) {
        status("Connection interrupted; trying again…");
        await sleep(500 * 2 ** attempt);
        continue;
      }
      if (response === null) return { status: 0, ok: false, data: { error: "offline", message: "The site cannot be reached. Please check your connection and reload; your progress is kept." } };
      let data = {};
      try {
        data = await response.json();
      } catch (error) {
        data = { error: "bad_response", message: `the server answered ${response.status}` };
      }
      return { status: response.status, ok: response.ok, data };
    }
  }

  function setProgress(progress) {
    if (!progress) return;
    const bar = document.querySelector(".progress");
    const percent = progress.total ? Math.round((100 * progress.done) / progress.total) : 0;
    bar.hidden = false;
    bar.setAttribute("aria-valuenow", String(percent));
    bar.querySelector(".progress-fill").style.width = `${percent}%`;
    document.querySelector(".progress-text").textContent = `${progress.done} of ${progress.total} done`;
  }

  // What the participant is told beside their code, by how the session ended.
  const OUTCOMES = {
    expired: ["Your places were given to others",
      "You were away longer than the study holds a place, and every item you had went to other participants before you answered one. Please return the study on your platform with this code."],
    failed_attention: ["Your answers cannot be used",
      "Some of the check items were not answered as they asked, so this study cannot use your answers. Please give this code on your platform, as its study page asks."],
  };

  function finish(code, redirectUrl, outcome) {
    // The token stays: the participant who opens the link again is shown this page again (the
    // server checks the browser's key and gives the code), not the consent. A decline keeps
    // nothing, so that coming back asks for consent again rather than taking it as given.
    if (outcome === "no_consent") localStorage.removeItem(storageKey(participant));
    else localStorage.setItem(storageKey(participant), token);
    $("resume-note").hidden = true;
    const told = OUTCOMES[outcome];
    if (told) {
      $("done-heading").textContent = told[0];
      $("outcome-note").textContent = told[1];
      $("outcome-note").hidden = false;
    }
    // Failed checks and lapsed places are not a normal finish, and should not look like one.
    $("done").classList.toggle("done-other", Boolean(told));
    $("completion-code").textContent = code;
    status("");
    clearProblem();
    show("done");
    if (redirectUrl) {
      $("redirect-link").href = redirectUrl;
      $("redirect-note").hidden = false;
      setTimeout(() => window.location.assign(redirectUrl), 3000);
    }
  }

  async function start(consent, resumeCode) {
    status("");
    const body = { participant_id: participant, platform: config.platform, consent, browser_key: browserKey(participant) };
    if (resumeCode) body.resume_code = resumeCode;
    const result = await call("POST", `/studies/${config.slug}/sessions`, body);
    if (!result.ok) {
      if (result.data.error === "session_elsewhere") {
        show("elsewhere");
        if (resumeCode) status("That resume code does not match this participant's session; please check it.");
        return;
      }
      if (result.data.error === "already_participated") {
        // Finished in another browser: its resume code brings the completion code here.
        problem(result.data.message, [["Enter my resume code", () => show("elsewhere")]]);
      } else if (["study_closed", "study_full"].includes(result.data.error)) {
        problem(result.data.message, [["Reload the page", reload]]);
      } else explain(result, () => start(consent, resumeCode));
      return;
    }
    clearProblem();
    token = result.data.session;
    if (result.data.resume_code) {
      $("resume-code").textContent = result.data.resume_code;
      $("resume-note").hidden = false;
    }
    if (result.data.completion_code !== undefined) {
      finish(result.data.completion_code, result.data.redirect_url, result.data.outcome);
      return;
    }
    localStorage.setItem(storageKey(participant), token);
    if (result.data.resumed) {
      welcomeBack = true;
      next();
    } else {
      show("instructions");
    }
  }

  function logEvent(slot, event, detail) {
    if (!token) return;
    call("POST", `/sessions/${token}/events`, {
      item: current ? current.item.id : null,
      slot,
      event,
      detail: String(detail || "").slice(0, 2000),
    });
  }

  function preload(stimuli) {
    for (const stimulus of stimuli || []) {
      if (preloaded.has(stimulus.url)) continue;
      const media = document.createElement(stimulus.media === "audio" ? "audio" : "video");
      media.preload = "auto";
      media.muted = true;
      media.src = stimulus.url;
      preloaded.set(stimulus.url, media);
    }
  }

  function unlockWhenWatched() {
    const watched = current.item.stimuli.every((s) => current.ended.has(s.slot));
    for (const button of $("choices").querySelectorAll("button")) button.disabled = !watched;
    if (watched && $("problem").hidden) status("You can answer now.");
  }

  // After a refusal for a clip not watched through: every clip of the item plays again from the
  // start, and the answers lock until it has.
  function replayCurrent() {
    if (!current) return;
    current.ended.clear();
    current.played = {};
    unlockWhenWatched();
    for (const media of $("stimuli").querySelectorAll("video, audio")) {
      media.controls = true;
      media.currentTime = 0;
    }
    const first = $("stimuli").querySelector("video, audio");
    if (first) first.play().catch(() => {});
    status("Play the clip" + (current.item.stimuli.length > 1 ? "s" : "") + " to the end to unlock the answers.");
  }

  function mediaElement(stimulus) {
    const figure = document.createElement("figure");
    figure.className = `slot slot-${stimulus.slot}`;
    const media = document.createElement(stimulus.media === "audio" ? "audio" : "video");
    media.src = stimulus.url;
    media.controls = true;
    media.preload = "auto";
    media.playsInline = true;
    media.setAttribute("playsinline", "");
    media.dataset.slot = stimulus.slot;
    media.setAttribute("aria-label", labelFor(stimulus.slot));
    // Only continuous playback counts: skipping ahead does not add to the seconds played.
    let last = 0;
    media.addEventListener("timeupdate", () => {
      const step = media.currentTime - last;
      if (step > 0 && step < 1.0) current.played[stimulus.slot] = (current.played[stimulus.slot] || 0) + step;
      last = media.currentTime;
    });
    media.addEventListener("seeked", () => {
      last = media.currentTime;
    });
    // Each clip is rated as it was made: at its own speed (the browser's menu offers others).
    media.addEventListener("ratechange", () => {
      if (media.playbackRate !== 1) media.playbackRate = 1;
    });
    media.addEventListener("ended", () => {
      current.ended.add(stimulus.slot);
      if (!config.allowReplay) media.controls = false;
      unlockWhenWatched();
    });
    media.addEventListener("error", () => {
      const error = media.error;
      logEvent(stimulus.slot, "error", error ? `code ${error.code}: ${error.message || ""}` : "unknown");
      problem("This clip could not be played. Reloading the page usually helps; your progress is kept.", [["Reload the page", reload]]);
    });
    media.addEventListener("stalled", () => logEvent(stimulus.slot, "stalled", ""));
    const caption = document.createElement("figcaption");
    caption.textContent = labelFor(stimulus.slot);
    figure.append(media, caption);
    return figure;
  }

  function labelFor(slot) {
    return { left: "Left", right: "Right", main: current && current.item.stimuli[0].media === "audio" ? "Recording" : "Video" }[slot];
  }

  function render(item) {
    current = { item, shownAt: performance.now(), played: {}, ended: new Set() };
    $("task").dataset.item = String(item.id);
    $("practice-badge").hidden = !item.practice;
    $("prompt").textContent = item.prompt;
    const stimuli = $("stimuli");
    stimuli.replaceChildren(...item.stimuli.map(mediaElement));
    const choices = $("choices");
    choices.replaceChildren(
      ...item.choices.map((choice) => {
        const button = document.createElement("button");
        button.type = "button";
        button.className = "choice";
        button.dataset.value = choice.value;
        button.disabled = true;
        button.innerHTML = `<kbd></kbd><span></span>`;
        button.querySelector("kbd").textContent = choice.key;
        button.querySelector("span").textContent = choice.label;
        button.dataset.key = choice.key;
        if (!touchOnly) button.setAttribute("aria-keyshortcuts", choice.key);
        button.addEventListener("click", () => answer(choice.value));
        return button;
      }),
    );
    show("task");
    const hint = "Play the clip" + (item.stimuli.length > 1 ? "s" : "") + " to the end to unlock the answers.";
    status((welcomeBack ? "Welcome back: you are continuing where you left off. " : "") + hint);
    welcomeBack = false;
  }

  async function next() {
    const result = await call("GET", `/sessions/${token}/next`);
    if (result.ok) {
      clearProblem();
      proceed(result.data);
    } else explain(result, next);
  }

  async function complete() {
    const done = await call("POST", `/sessions/${token}/complete`);
    if (done.ok) finish(done.data.completion_code, done.data.redirect_url, done.data.outcome);
    else if (done.data.error === "not_finished") next();
    else explain(done, complete);
  }

  // Show what `next` answered (a recorded answer carries the same, so no request is needed).
  async function proceed(shown) {
    setProgress(shown.progress);
    if (shown.item === null) {
      complete();
      return;
    }
    render(shown.item);
    preload(shown.preload);
  }

  let sending = false;
  async function answer(value) {
    if (!current || sending) return;
    const buttons = [...$("choices").querySelectorAll("button")];
    if (buttons.some((b) => b.disabled)) return;
    sending = true;
    buttons.forEach((b) => (b.disabled = true));
    const result = await call("POST", `/sessions/${token}/responses`, {
      item: current.item.id,
      answer: value,
      response_ms: Math.round(performance.now() - current.shownAt),
      played: current.played,
    });
    sending = false;
    if (result.ok) {
      clearProblem();
      if (current.item.practice && current.item.feedback) {
        // The practice item is not rated: say so, and what it showed, before the first real one.
        $("feedback-text").textContent = current.item.feedback;
        $("feedback").hidden = false;
        const onward = $("feedback-continue");
        onward.onclick = () => {
          $("feedback").hidden = true;
          proceed(result.data.next);
        };
        onward.focus();
        status("");
      } else proceed(result.data.next);
    } else {
      // The answers stay locked until the participant acts on the problem.
      explain(result, () => {
        unlockWhenWatched();
        answer(value);
      });
    }
  }

  // Keys answer whatever has the focus: the capture phase sees a key before a focused player
  // (whose own controls would otherwise take it after its play button is clicked).
  window.addEventListener(
    "keydown",
    (event) => {
      if ($("task").hidden || event.altKey || event.ctrlKey || event.metaKey) return;
      if (event.target instanceof HTMLInputElement) return;
      const button = [...$("choices").querySelectorAll("button")].find((b) => b.dataset.key === event.key);
      if (button) {
        event.preventDefault();
        event.stopPropagation();
        if (!button.disabled && $("problem").hidden) answer(button.dataset.value);
      }
    },
    true,
  );

  function begin() {
    const saved = localStorage.getItem(storageKey(participant));
    if (saved) {
      token = saved;
      start(true);
    } else {
      show("consent");
    }
  }

  // Before the first clip of a study with sound: a spoken number to pick out, so that nobody
  // rates clips they cannot hear. Passed once per browser and study.
  const soundKey = () => `${storageKey(participant)}:sound`;
  let soundTry = 0;
  function soundCheck() {
    const clips = config.soundCheck || [];
    if (!clips.length || localStorage.getItem(soundKey())) {
      next();
      return;
    }
    const clip = clips[soundTry % clips.length];
    $("sound-check-audio").src = clip.url;
    $("sound-check-audio").dataset.digit = String(clip.digit);
    show("sound-check");
  }

  function soundAnswer(digit) {
    const clips = config.soundCheck;
    if (digit === clips[soundTry % clips.length].digit) {
      localStorage.setItem(soundKey(), "1");
      $("sound-check-result").textContent = "";
      next();
      return;
    }
    soundTry += 1;
    $("sound-check-result").textContent =
      "That was not the number. Check that your sound is on and turned up, then play the new recording.";
    soundCheck();
  }

  if (!$("consent")) return; // a closed study
  $("consent-yes").addEventListener("click", () => start(true));
  $("consent-no").addEventListener("click", () => start(false));
  $("start").addEventListener("click", soundCheck);
  for (const button of document.querySelectorAll("#sound-check-choices button")) {
    button.addEventListener("click", () => soundAnswer(Number(button.dataset.digit)));
  }
  $("resume-form").addEventListener("submit", (event) => {
    event.preventDefault();
    const code = $("resume-input").value.trim();
    if (code) start(true, code);
  });
  $("identify-form").addEventListener("submit", (event) => {
    event.preventDefault();
    participant = $("participant-id").value.trim();
    if (participant) begin();
  });
  if (participant) begin();
  else show("identify");
})();
